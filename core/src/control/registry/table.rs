//! The table of preconstructed controllers.

use crate::control::Controller;

/// One named, preconstructed controller.
pub struct ControllerEntry<const N: usize> {
    pub name: &'static str,
    pub controller: Box<dyn Controller<N>>,
}

/// Every controller the daemon can switch to, built before the loop starts.
pub struct ControllerTable<const N: usize> {
    entries: Vec<ControllerEntry<N>>,
    /// The controller that runs submitted trajectories when the active one does not track
    /// them (`Controller::tracks_trajectories`); None: trajectories run on the active one.
    tracking: Option<usize>,
}

impl<const N: usize> Default for ControllerTable<N> {
    fn default() -> Self {
        Self {
            entries: Vec::new(),
            tracking: None,
        }
    }
}

impl<const N: usize> ControllerTable<N> {
    pub fn push(&mut self, controller: Box<dyn Controller<N>>) {
        let name = controller.name();
        self.entries.push(ControllerEntry { name, controller });
    }

    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.entries.iter().position(|e| e.name == name)
    }

    pub fn names(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.entries.iter().map(|e| e.name)
    }

    pub fn len(&self) -> usize {
        self.entries.len()
    }

    pub fn is_empty(&self) -> bool {
        self.entries.is_empty()
    }

    pub fn get(&self, index: usize) -> Option<&dyn Controller<N>> {
        self.entries
            .get(index)
            .map(|e| e.controller.as_ref() as &dyn Controller<N>)
    }

    /// Designate the tracking controller (an index of a controller that tracks trajectories).
    pub fn set_tracking(&mut self, index: Option<usize>) {
        self.tracking = index;
    }

    /// The tracking controller, if one is designated.
    pub fn tracking(&self) -> Option<usize> {
        self.tracking
    }

    pub fn get_mut(&mut self, index: usize) -> Option<&mut dyn Controller<N>> {
        self.entries
            .get_mut(index)
            .map(|e| e.controller.as_mut() as &mut dyn Controller<N>)
    }
}
