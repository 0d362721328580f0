//! Cycle records, their MCAP schemas and encodings, and re-simulation.
//!
//! Pure: no files, no clocks. The daemon's recorder writes these bytes into MCAP files and
//! `armctl replay` reads them back and re-runs them ([`resim`]); see `docs/recording.md`.

pub mod cdr;
mod clock;
mod cycle;
mod events;
mod message;
mod metadata;
pub mod qos;
pub mod resim;
pub mod schema;
mod topic;
pub mod viewer;

pub use clock::LoopClock;
pub use cycle::{pose_arrays, pose_from_arrays, CycleRecord, GoalKind, UnrecordedInput};
pub use events::{controller_name, derived_events, obstacles_event, obstacles_of_event};
pub use message::{
    decode_into_record, decode_joint_state, event_kind, ns_from_stamp, stamp_from_ns, CycleEncoder,
    JointStateMsg, MessageError, RecordEvent, RecordStatus, BASE_FRAME,
};
pub use metadata::{MetadataError, RecordingMetadata, METADATA_NAME};
pub use topic::Topic;
