#!/usr/bin/env bash
# The workspace's rust-version is the true minimum: no dependency in the resolved graph
# declares a higher rust-version than the one [workspace.package] states (docs/architecture.md,
# "Toolchain"). Exits 1 naming every dependency that does.
#
# What this proves: the stated minimum is at least every dependency's own declared minimum.
# What it does not: that the workspace builds with that compiler (only the installed toolchain
# is run here), nor anything about dependencies that declare no rust-version. clippy's
# incompatible_msrv lint (part of `cargo clippy -D warnings`) checks this workspace's own use of
# std items newer than the stated minimum.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo metadata --format-version 1 --locked | python3 -c '
import json, sys

def version(v):
    parts = [int(x) for x in v.split(".")]
    return tuple(parts + [0] * (3 - len(parts)))

def show(v):
    return ".".join(map(str, v))

meta = json.load(sys.stdin)
members = set(meta["workspace_members"])
used = {n["id"] for n in meta["resolve"]["nodes"]}
stated = {p["rust_version"] for p in meta["packages"] if p["id"] in members}
if len(stated) != 1 or None in stated:
    sys.exit(f"check-msrv: workspace members state rust-version {sorted(map(str, stated))}; expected one value")
(ours,) = stated
higher = sorted(
    (version(p["rust_version"]), p["name"], p["version"])
    for p in meta["packages"]
    if p["id"] in used and p["id"] not in members and p.get("rust_version")
    and version(p["rust_version"]) > version(ours)
)
if higher:
    for v, name, ver in higher:
        print(f"check-msrv: {name} {ver} needs rust {show(v)}, the workspace states {ours}")
    sys.exit(1)
declared = [version(p["rust_version"]) for p in meta["packages"] if p["id"] in used and p.get("rust_version")]
print(f"check-msrv: rust-version {ours}: no dependency declares more (highest declared: {show(max(declared))})")
'
