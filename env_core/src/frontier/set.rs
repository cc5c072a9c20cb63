//! The set of frontier cells: membership flags, a member list and this step's changes.

/// Frontier cells with O(1) insert, remove and membership, and the step's delta.
#[derive(Debug, Clone)]
pub struct FrontierSet {
    /// Position of each cell in `members`, or `NONE`.
    position: Vec<u32>,
    members: Vec<u32>,
    added: Vec<u32>,
    removed: Vec<u32>,
}

const NONE: u32 = u32::MAX;

impl FrontierSet {
    /// An empty set over a grid of `cells` cells.
    pub fn new(cells: usize) -> Self {
        Self {
            position: vec![NONE; cells],
            members: Vec::new(),
            added: Vec::new(),
            removed: Vec::new(),
        }
    }

    /// Empty the set (new episode).
    pub fn clear(&mut self) {
        for &m in &self.members {
            self.position[m as usize] = NONE;
        }
        self.members.clear();
        self.begin_step();
    }

    /// Forget the delta of the previous step.
    pub fn begin_step(&mut self) {
        self.added.clear();
        self.removed.clear();
    }

    /// Whether cell `index` is a frontier cell.
    #[inline]
    pub fn contains(&self, index: usize) -> bool {
        self.position[index] != NONE
    }

    /// Make `index` a frontier cell or not; records the change if there is one.
    #[inline]
    pub fn set(&mut self, index: usize, frontier: bool) {
        if frontier {
            self.insert(index);
        } else {
            self.remove(index);
        }
    }

    /// Add cell `index` (no-op if present).
    #[inline]
    pub fn insert(&mut self, index: usize) {
        if self.position[index] == NONE {
            #[allow(clippy::cast_possible_truncation)] // cells and members < MAX_CELLS = 2²⁶
            {
                self.position[index] = self.members.len() as u32;
                self.members.push(index as u32);
                self.added.push(index as u32);
            }
        }
    }

    /// Remove cell `index` (no-op if absent).
    #[inline]
    pub fn remove(&mut self, index: usize) {
        let p = self.position[index];
        if p != NONE {
            let last = self.members.pop().unwrap_or(NONE);
            if last as usize != index {
                self.members[p as usize] = last;
                self.position[last as usize] = p;
            }
            self.position[index] = NONE;
            #[allow(clippy::cast_possible_truncation)]
            self.removed.push(index as u32);
        }
    }

    /// The frontier cells, in no particular order.
    pub fn cells(&self) -> &[u32] {
        &self.members
    }
    /// Number of frontier cells.
    pub fn len(&self) -> usize {
        self.members.len()
    }
    /// Whether there is no frontier cell.
    pub fn is_empty(&self) -> bool {
        self.members.is_empty()
    }
    /// Cells added since the last [`FrontierSet::begin_step`] (a cell removed and re-added
    /// within one step appears in both lists).
    pub fn added(&self) -> &[u32] {
        &self.added
    }
    /// Cells removed since the last [`FrontierSet::begin_step`].
    pub fn removed(&self) -> &[u32] {
        &self.removed
    }
    /// The cells in ascending index order (allocates; for tests and read access).
    pub fn sorted(&self) -> Vec<u32> {
        let mut v = self.members.clone();
        v.sort_unstable();
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn behaves_like_a_btreeset(ops in proptest::collection::vec((0u32..64, any::<bool>()), 0..300)) {
            let mut s = FrontierSet::new(64);
            let mut reference = std::collections::BTreeSet::new();
            for (i, add) in ops {
                s.set(i as usize, add);
                if add { reference.insert(i); } else { reference.remove(&i); }
                prop_assert_eq!(s.contains(i as usize), add);
            }
            prop_assert_eq!(s.sorted(), reference.into_iter().collect::<Vec<_>>());
        }
    }

    #[test]
    fn index_zero_is_a_cell_like_any_other() {
        let mut s = FrontierSet::new(4);
        s.insert(0);
        assert!(s.contains(0));
        s.insert(3);
        s.remove(0);
        assert!(!s.contains(0) && s.contains(3));
        assert_eq!(s.removed(), &[0]);
    }
}
