//! Which robots' scans observed each cell, for the overlap between robots.

/// No scan has observed the cell.
const NONE: u16 = u16::MAX;
/// Scans of two or more distinct robots observed the cell.
const SHARED: u16 = u16::MAX - 1;

/// Per cell, the first robot whose scan observed it, or the mark that several robots' scans did;
/// and the number of cells so marked (the overlap).
///
/// A cell is *observed* by a scan when the scan's replay into the belief touches it: a miss
/// before the measured end-point or the hit on the wall cell, whether or not the log-odds
/// changed (a free cell at the clamp still counts). Marking is O(1) per touched cell, so the
/// bookkeeping costs what the scan costs, never the map's size. One `u16` per cell, allocated
/// and cleared by [`Observers::reset`] only for teams of two or more robots: a single robot has
/// no overlap and pays nothing.
#[derive(Debug, Clone, Default)]
pub struct Observers {
    /// First observer's id, [`NONE`] or [`SHARED`].
    first: Vec<u16>,
    shared: u64,
}

impl Observers {
    /// No cell observed, for a grid of `cells` cells and a team of `robots`.
    pub fn reset(&mut self, cells: usize, robots: usize) {
        self.first.clear();
        self.shared = 0;
        if (2..usize::from(SHARED)).contains(&robots) {
            self.first.resize(cells, NONE);
        } else {
            self.first.shrink_to_fit();
        }
    }

    /// Whether the per-cell marks are kept (teams of two or more robots).
    pub fn is_tracking(&self) -> bool {
        !self.first.is_empty()
    }

    /// Record that `robot`'s scan observed cell `index`.
    #[inline]
    pub fn mark(&mut self, index: usize, robot: u16) {
        let Some(first) = self.first.get_mut(index) else {
            return;
        };
        if *first == robot || *first == SHARED {
            return;
        }
        if *first == NONE {
            *first = robot;
        } else {
            *first = SHARED;
            self.shared += 1;
        }
    }

    /// Cells observed by the scans of two or more distinct robots.
    pub fn shared_cells(&self) -> u64 {
        self.shared
    }

    /// The first robot whose scan observed cell `index`, while no other robot's has; `None`
    /// for cells nobody or several robots observed, and when marks are not kept.
    pub fn sole_observer(&self, index: usize) -> Option<u16> {
        self.first.get(index).copied().filter(|&f| f != NONE && f != SHARED)
    }

    /// Whether cell `index` was observed by two or more robots.
    pub fn is_shared(&self, index: usize) -> bool {
        self.first.get(index) == Some(&SHARED)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use std::collections::{BTreeSet, HashMap};

    #[test]
    fn one_robot_keeps_no_marks_and_no_overlap() {
        let mut o = Observers::default();
        o.reset(100, 1);
        assert!(!o.is_tracking());
        o.mark(3, 0);
        o.mark(3, 1);
        assert_eq!(o.shared_cells(), 0);
        o.reset(100, 2);
        assert!(o.is_tracking());
        o.mark(3, 0);
        o.mark(3, 0);
        assert_eq!(o.shared_cells(), 0, "the same robot twice is no overlap");
        assert_eq!(o.sole_observer(3), Some(0));
        o.mark(3, 1);
        o.mark(3, 1);
        o.mark(3, 0);
        assert_eq!(o.shared_cells(), 1, "a cell counts once");
        assert!(o.is_shared(3) && o.sole_observer(3).is_none());
        o.reset(100, 2);
        assert_eq!(o.shared_cells(), 0, "reset clears");
        assert!(!o.is_shared(3) && o.sole_observer(3).is_none());
    }

    proptest! {
        /// Any sequence of marks: the counter equals the cells with two or more distinct
        /// observers, counted from the sets of observers per cell.
        #[test]
        fn shared_count_equals_cells_with_two_distinct_observers(
            robots in 2usize..6,
            marks in proptest::collection::vec((0usize..64, 0u16..6), 0..300),
        ) {
            let mut o = Observers::default();
            o.reset(64, robots);
            let mut sets: HashMap<usize, BTreeSet<u16>> = HashMap::new();
            for (cell, robot) in marks {
                let robot = robot % u16::try_from(robots).unwrap();
                o.mark(cell, robot);
                sets.entry(cell).or_default().insert(robot);
                let expected = sets.values().filter(|s| s.len() >= 2).count() as u64;
                prop_assert_eq!(o.shared_cells(), expected);
                prop_assert_eq!(o.is_shared(cell), sets[&cell].len() >= 2);
            }
        }
    }
}
