//! The registered robot as a concrete model, for controllers that hold one of their own.

use crate::model::{robot_by_name, AnyRobot, SerialChain};
use std::any::Any;

/// The built-in robot `robot` as an `N`-joint serial chain, if it is one.
pub(super) fn serial_chain<const N: usize>(robot: &str) -> Option<SerialChain<N>> {
    let any: Box<dyn Any> = match robot_by_name(robot).ok()? {
        AnyRobot::Serial2(c) => Box::new(c),
        AnyRobot::Serial6(c) => Box::new(c),
        AnyRobot::Hyriso(_) => return None,
    };
    any.downcast::<SerialChain<N>>().ok().map(|c| *c)
}
