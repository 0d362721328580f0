//! armd's own iceoryx2 service type: iceoryx2's `ipc::Service` with every resource a file.
//!
//! iceoryx2's `ipc::Service` keeps its shared memory, dynamic configurations, connections,
//! event state and the global management segment as POSIX shared memory, flat in `/dev/shm`:
//! a sticky, world-writable directory where any local user can pre-create a name, and where
//! the global management segment is created 0666 (anyone could write garbage into it or
//! truncate it, issue 17). iceoryx2-cal has file-backed variants of every one of these
//! building blocks that live under the configuration's root directory instead; this type is
//! `ipc::Service` with those variants. With the root directory private to the service user
//! ([`super::root`]), nothing armd depends on sits in a place another user can write.
//!
//! | resource | `ipc::Service` | [`Service`] |
//! |---|---|---|
//! | static service/node configuration | file under the root | same |
//! | dynamic configuration, global management segment | `/dev/shm` | file under the root |
//! | payload data segments (fixed and resizable) | `/dev/shm` | file under the root |
//! | zero-copy connections | `/dev/shm` | file under the root |
//! | events | Unix datagram socket under the root + state in `/dev/shm` | socket + state file under the root |
//! | node monitoring | file lock under the root | same |
//!
//! The root must be on a RAM file system (tmpfs: `/run`, `$XDG_RUNTIME_DIR`) so that these
//! mappings cost what shared memory costs; the default roots are ([`super::root`]).

use core::fmt::Debug;

use iceoryx2::service::internal::ServiceInternal;
use iceoryx2_bb_elementary_traits::testing::abandonable::Abandonable;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use iceoryx2_bb_lock_free::mpmc::counting_bit_set::RelocatableCountingBitSet;
use iceoryx2_cal::event::trigger::unix_datagram_socket::GenericUnixDatagramSocketTrigger;
use iceoryx2_cal::event::trigger::State;
use iceoryx2_cal::shm_allocator::bump_allocator::BumpAllocator;
use iceoryx2_cal::shm_allocator::pool_allocator::PoolAllocator;
use iceoryx2_cal::{
    arc_sync_policy, bag, dynamic_storage, hash, monitoring, reactor, resizable_shared_memory,
    serialize, shared_memory, static_storage, zero_copy_connection,
};

/// The service type every armd node, service and port is created with.
#[derive(Debug, Clone)]
pub struct Service {}

/// Event notification: iceoryx2's Unix-datagram trigger (the socket under the root), its
/// counting bit set kept in a file under the root rather than in `/dev/shm`.
type FileEvent = GenericUnixDatagramSocketTrigger<
    RelocatableCountingBitSet,
    dynamic_storage::file::Storage<State<RelocatableCountingBitSet, ()>>,
>;

impl iceoryx2::service::Service for Service {
    type StaticStorage = static_storage::file::Storage;
    type ConfigSerializer = serialize::recommended::Recommended;
    type PersistentDynamicStorage<T: Debug + Send + Sync + ZeroCopySend + 'static> =
        dynamic_storage::file::Storage<T>;
    type Bag = bag::recommended::Recommended;
    type DynamicStorage<T: Debug + Send + Sync + ZeroCopySend + 'static> =
        dynamic_storage::file::Storage<T>;
    type ServiceNameHasher = hash::recommended::Recommended;
    type SharedMemory = shared_memory::file::Memory<PoolAllocator>;
    type ResizableSharedMemory = resizable_shared_memory::dynamic::DynamicMemory<
        PoolAllocator,
        shared_memory::file::Memory<PoolAllocator>,
    >;
    type Connection = zero_copy_connection::file::Connection;
    type Event = FileEvent;
    type Monitoring = monitoring::file_lock::FileLockMonitoring;
    type Reactor = reactor::recommended::Ipc;
    type ArcThreadSafetyPolicy<T: Send + Debug + Abandonable> =
        arc_sync_policy::single_threaded::SingleThreaded<T>;
    type BlackboardMgmt<KeyType: Send + Sync + Debug + ZeroCopySend + 'static> =
        dynamic_storage::file::Storage<KeyType>;
    type BlackboardPayload = shared_memory::file::Memory<BumpAllocator>;
    type UniqueId = iceoryx2::unique_id_generator::unique_system_id::UniqueSystemId;
}

impl ServiceInternal<Service> for Service {}
