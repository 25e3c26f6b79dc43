//! Region growing by node merging on the guards' dependency DAGs (paper §4.2).
//!
//! Every guard `k` has its DAG (see [`super::dependency`]); a node may take colour `k` once all
//! its `k`-predecessors have colour `k`. Colouring a tet with `k` *kills* every other guard's
//! node containing it, and with it all that guard's descendants (they can no longer take that
//! colour: their predecessor has another one). The growth:
//!
//! 1. pre-merges each guard's one-ring (the roots of its DAG), guards in order;
//! 2. repeatedly merges the ready node with the highest priority: first nodes with a single
//!    remaining colour (the paper's "visible from that guard alone", generalised to nodes that
//!    become exclusive during the growth — merging those harms no one), then the node whose
//!    cost `f(k, n)` exceeds the best cost among its other live colours by the most (the
//!    paper's cost difference), into the colour with that cost.
//!
//! The priority queue is lazy (a node's key changes only when one of its tets loses a colour;
//! a fresh entry is pushed then, stale ones are skipped). Ties break by larger cost, then
//! lower guard index, then lower node id: the result is deterministic.
//!
//! Cost: O((N + E) log N) over all guards' nodes N and edges E, plus the kills, each node
//! killed at most once.

use super::dependency::{Graph, Region};
use crate::mesh::NONE;
use std::cmp::Reverse;
use std::collections::BinaryHeap;

type Key = (bool, i64, u64, Reverse<u32>, Reverse<u32>);

struct State<'a> {
    region: &'a Region<'a>,
    graphs: &'a [Graph],
    /// Colour (guard index) per region position.
    colour: Vec<u32>,
    alive: Vec<Vec<bool>>,
    remaining: Vec<Vec<u32>>,
    /// Per region position: the (guard, node) options, guard-ascending.
    opt_offsets: Vec<usize>,
    opts: Vec<(u32, u32)>,
    heap: BinaryHeap<(Key, u32, u32)>,
}

impl<'a> State<'a> {
    fn new(region: &'a Region<'a>, graphs: &'a [Graph]) -> State<'a> {
        let n = region.tets.len();
        let mut counts = vec![0usize; n + 1];
        for g in graphs {
            for l in 0..n {
                if g.node_of[l] != NONE {
                    counts[l + 1] += 1;
                }
            }
        }
        for l in 0..n {
            counts[l + 1] += counts[l];
        }
        let mut fill = counts.clone();
        let mut opts = vec![(0u32, 0u32); counts[n]];
        for (k, g) in graphs.iter().enumerate() {
            for l in 0..n {
                let v = g.node_of[l];
                if v != NONE {
                    opts[fill[l]] = (k as u32, v);
                    fill[l] += 1;
                }
            }
        }
        State {
            region,
            graphs,
            colour: vec![NONE; n],
            alive: graphs.iter().map(|g| vec![true; g.n_nodes()]).collect(),
            remaining: graphs.iter().map(|g| g.n_pred.clone()).collect(),
            opt_offsets: counts,
            opts,
            heap: BinaryHeap::new(),
        }
    }

    #[inline]
    fn options(&self, l: usize) -> &[(u32, u32)] {
        &self.opts[self.opt_offsets[l]..self.opt_offsets[l + 1]]
    }

    #[inline]
    fn pos(&self, t: u32) -> usize {
        // Members of a graph node are always in the region.
        self.region.local[t as usize] as usize
    }

    fn key(&self, k: u32, v: u32) -> Key {
        let g = &self.graphs[k as usize];
        let mut exclusive = true;
        let mut best_other = 0u64;
        for &t in g.members.row(v as usize) {
            for &(j, w) in self.options(self.pos(t)) {
                if j != k && self.alive[j as usize][w as usize] {
                    exclusive = false;
                    best_other = best_other.max(self.graphs[j as usize].cost[w as usize]);
                }
            }
        }
        let c = g.cost[v as usize];
        (
            exclusive,
            c as i64 - best_other as i64,
            c,
            Reverse(k),
            Reverse(v),
        )
    }

    fn push(&mut self, k: u32, v: u32) {
        let key = self.key(k, v);
        self.heap.push((key, k, v));
    }

    #[inline]
    fn ready(&self, k: u32, v: u32) -> bool {
        self.alive[k as usize][v as usize] && self.remaining[k as usize][v as usize] == 0
    }

    /// Kill node `v` of guard `j` and everything depending on it.
    fn kill(&mut self, j: u32, v: u32) {
        let mut stack = vec![v];
        self.alive[j as usize][v as usize] = false;
        let graphs = self.graphs;
        let mut touched: Vec<(u32, u32)> = Vec::new();
        while let Some(x) = stack.pop() {
            let g = &graphs[j as usize];
            for &s in g.succ.row(x as usize) {
                if self.alive[j as usize][s as usize] {
                    self.alive[j as usize][s as usize] = false;
                    stack.push(s);
                }
            }
            for &t in g.members.row(x as usize) {
                let l = self.pos(t);
                if self.colour[l] != NONE {
                    continue;
                }
                for &(i, w) in self.options(l) {
                    if i != j && self.ready(i, w) {
                        touched.push((i, w));
                    }
                }
            }
        }
        touched.sort_unstable();
        touched.dedup();
        for (i, w) in touched {
            if self.ready(i, w) {
                self.push(i, w);
            }
        }
    }

    fn merge(&mut self, k: u32, v: u32) {
        let graphs = self.graphs;
        let g = &graphs[k as usize];
        self.alive[k as usize][v as usize] = false;
        for &t in g.members.row(v as usize) {
            let l = self.pos(t);
            self.colour[l] = k;
        }
        for &t in g.members.row(v as usize) {
            let l = self.pos(t);
            let others: Vec<(u32, u32)> = self
                .options(l)
                .iter()
                .copied()
                .filter(|&(j, w)| j != k && self.alive[j as usize][w as usize])
                .collect();
            for (j, w) in others {
                if self.alive[j as usize][w as usize] {
                    self.kill(j, w);
                }
            }
        }
        for &s in g.succ.row(v as usize) {
            let r = &mut self.remaining[k as usize][s as usize];
            *r -= 1;
            if *r == 0 && self.alive[k as usize][s as usize] {
                self.push(k, s);
            }
        }
    }
}

/// Grow the guards of `graphs` (guard `k` = `graphs[k]`) over `region`. Returns the guard
/// index of each region position, or `NONE` for tets no guard could take.
pub(crate) fn grow(region: &Region, graphs: &[Graph]) -> Vec<u32> {
    let mut st = State::new(region, graphs);
    // 1. One-rings: the roots of each guard's DAG, guards in order.
    for (k, g) in graphs.iter().enumerate() {
        for v in 0..g.n_nodes() {
            if g.n_pred[v] == 0 && st.alive[k][v] {
                st.merge(k as u32, v as u32);
            }
        }
    }
    // 2. Priority merging.
    while let Some((key, k, v)) = st.heap.pop() {
        if !st.ready(k, v) || st.key(k, v) != key {
            continue;
        }
        st.merge(k, v);
    }
    st.colour
}
