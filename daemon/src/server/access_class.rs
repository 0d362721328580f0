//! A socket client's class (issue 17 §1.3): read-only when its uid belongs to one of
//! `[access] read_only_groups` — as primary group or supplementary one, resolved with
//! getgrouplist(3) when it connects (plus the effective gid `SO_PEERCRED` reports) — else an
//! operator. A read-only client gets every read (status, config, recording status) and
//! `hold`: anyone allowed to watch the arm may stop it. Every other commanding request is
//! refused `read_only` with the rule named.

use armd_core::trajectory::RejectCode;
use armd_core::wire::RequestKind;

use crate::server::reply::Reply;
use crate::server::socket::Peer;

/// What a socket client may do.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) enum ClientClass {
    /// Everything armctl offers.
    Operator,
    /// Reads and hold; `group` is the read-only group that made it so.
    ReadOnly { group: String },
}

/// The configured read-only groups, resolved once at start.
#[derive(Clone, Debug, Default)]
pub(crate) struct ReadOnlyRule {
    groups: Vec<(String, u32)>,
}

impl ReadOnlyRule {
    pub(crate) fn new(groups: Vec<(String, u32)>) -> Self {
        Self { groups }
    }

    /// The class of the process at the other end of a connection.
    pub(crate) fn class_of(&self, peer: Peer) -> ClientClass {
        if self.groups.is_empty() {
            return ClientClass::Operator;
        }
        let mut gids = user_groups(peer.uid, peer.gid);
        gids.push(peer.gid);
        match self.groups.iter().find(|(_, gid)| gids.contains(gid)) {
            Some((group, _)) => ClientClass::ReadOnly {
                group: group.clone(),
            },
            None => ClientClass::Operator,
        }
    }
}

/// Whether a read-only client may make a request of `kind`.
pub(crate) fn read_only_may(kind: RequestKind) -> bool {
    !kind.is_commanding() || kind == RequestKind::Hold
}

/// The answer to a commanding request a read-only client may not make.
pub(crate) fn read_only_refusal(kind: RequestKind, uid: u32, group: &str) -> Reply {
    Reply::rejected(
        RejectCode::ReadOnly,
        format!(
            "read-only client: uid {uid} is in group {group:?} ([access] read_only_groups in the daemon's config), which may read status and hold the arm but not {}",
            kind.name()
        ),
    )
}

/// Every group of user `uid` whose primary group is `gid` (getgrouplist(3); just `gid` when
/// the uid has no passwd entry).
pub(crate) fn user_groups(uid: u32, gid: u32) -> Vec<u32> {
    let Some(name) = armd_ipc::iceoryx::root::passwd_name(uid) else {
        return vec![gid];
    };
    let Ok(name) = std::ffi::CString::new(name) else {
        return vec![gid];
    };
    let mut groups: Vec<libc::gid_t> = vec![0; 64];
    loop {
        let mut n = groups.len() as libc::c_int;
        // SAFETY: `groups` holds `n` gids; getgrouplist writes at most `n` and sets `n` to
        // the number the user has (more than given: it returns -1 and we grow the buffer).
        let rc = unsafe { libc::getgrouplist(name.as_ptr(), gid, groups.as_mut_ptr(), &mut n) };
        if rc >= 0 {
            groups.truncate(n.max(0) as usize);
            return groups;
        }
        if (n as usize) <= groups.len() || groups.len() >= 1 << 16 {
            return vec![gid];
        }
        groups.resize(n as usize, 0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_and_hold_are_allowed_and_every_command_else_is_refused_naming_the_rule() {
        for kind in [
            RequestKind::GetConfig,
            RequestKind::RecordingStatus,
            RequestKind::Hold,
        ] {
            assert!(read_only_may(kind), "{}", kind.name());
        }
        for kind in [
            RequestKind::SubmitTrajectory,
            RequestKind::Cancel,
            RequestKind::Resume,
            RequestKind::SwitchController,
            RequestKind::StartRecording,
            RequestKind::StopRecording,
            RequestKind::SetObstacles,
        ] {
            assert!(!read_only_may(kind), "{}", kind.name());
        }
        let r = read_only_refusal(RequestKind::SubmitTrajectory, 1002, "armd-view");
        assert_eq!(r.header.code, RejectCode::ReadOnly as u32);
        assert_eq!(
            r.text,
            "read-only client: uid 1002 is in group \"armd-view\" ([access] read_only_groups in the daemon's config), which may read status and hold the arm but not submit_trajectory"
        );
    }

    #[test]
    fn the_class_follows_primary_and_supplementary_groups() {
        // root (uid 0) has primary group root (gid 0) on every host.
        assert!(user_groups(0, 0).contains(&0));
        let peer = Peer {
            uid: 0,
            gid: 0,
            pid: 1,
        };
        assert_eq!(
            ReadOnlyRule::new(vec![("root".into(), 0)]).class_of(peer),
            ClientClass::ReadOnly {
                group: "root".into()
            }
        );
        assert_eq!(
            ReadOnlyRule::new(vec![("other".into(), 54321)]).class_of(peer),
            ClientClass::Operator
        );
        assert_eq!(
            ReadOnlyRule::default().class_of(peer),
            ClientClass::Operator
        );
        // A uid without a passwd entry: its effective gid alone.
        assert_eq!(user_groups(4_000_000_000, 777), vec![777]);
    }
}
