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
//!    become exclusive during the growth — merging those harms no one), then by [`Priority`]:
//!    - `CostDifference` (the paper): the node whose cost `f(k, n)` exceeds the best cost
//!      among its other live colours by the most, into the colour with that cost;
//!    - `Distance`: the ready (node, guard) pair with the guard nearest to the node — fronts
//!      advance at equal speed and meet half-way (Voronoi-like parts);
//!    - `Exclusive` (default): the difference of *exclusive stakes* — the exclusive tets (no
//!      other guard can ever take them: losing their predecessors is what creates leftovers)
//!      that depend on the node, counted per exclusive component with exact reachability
//!      (see `exclusive_stakes`); equal non-zero stakes go to the lower guard index
//!      consistently (splitting such a region would cut both guards off), nodes with no stake
//!      at all go to the nearest guard (fronts meet half-way).
//!
//! The priority queue is lazy (a node's key changes only when one of its tets loses a colour,
//! or at a refresh of the stakes; a fresh entry is pushed then, and an entry counts only while
//! it is its node's latest, so a popped entry needs no recomputed key). Remaining ties break
//! by lower guard index, then lower node id: the result is deterministic.
//!
//! Cost: O((N + E) log N) over all guards' nodes N and edges E, plus the kills, each node
//! killed at most once.

use super::dependency::{Graph, Region};
use crate::mesh::NONE;
use serde::{Deserialize, Serialize};
use std::cmp::Reverse;
use std::collections::BinaryHeap;
use std::sync::atomic::{AtomicBool, Ordering};

/// Order in which contested nodes are merged (see the module doc).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Priority {
    /// The paper's cost difference on all descendants (spanning forest).
    CostDifference,
    /// Nearest guard first.
    Distance,
    /// Cost difference on exclusive descendants, then nearest guard.
    #[default]
    Exclusive,
}

/// (exclusive node, primary, class, secondary, guard, node); larger is merged first.
type Key = (bool, i64, bool, i64, Reverse<u32>, Reverse<u32>);

/// Bits available for exact exclusive-component reachability.
const STAKE_BITS: usize = 64;

/// The exclusive stakes are recomputed each time `1 / REFRESHES` of the region has newly
/// become exclusive (one live option left).
const REFRESHES: usize = 128;

/// Per node of `g`: the number of *exclusive* tets (tets no other guard can take any more,
/// weighted per node by `w`) that depend on it. Exclusive nodes are grouped into components
/// (connected through the DAG's edges); for the `STAKE_BITS` largest components reachability
/// is exact (a bitmask propagated from the leaves: a node's stake includes a whole component
/// as soon as any of its members depends on the node); smaller components are counted on the
/// spanning forest. Dead nodes (`alive` false) carry nothing. Linear in the part of the DAG
/// listed in `nodes` (ascending, a superset of the alive nodes: those alive at the guard's
/// previous refresh), so refreshes get cheaper as the growth proceeds.
fn exclusive_stakes(
    g: &Graph,
    w: &[u64],
    alive: &[bool],
    nodes: &[u32],
    sc: &mut Scratch,
    out: &mut [u64],
) {
    let n = g.n_nodes();
    // Only alive nodes are read or written: `nodes` lists them in ascending order (a superset
    // is fine: dead ones are skipped), and a node with `w > 0` is alive. Entries of dead nodes
    // in the buffers are stale and never looked at.
    fn fit<T: Copy + Default>(b: &mut Vec<T>, n: usize) {
        if b.len() < n {
            b.resize(n, T::default());
        }
    }
    fit(&mut sc.comp, n);
    fit(&mut sc.bit_of, n);
    fit(&mut sc.size, n);
    fit(&mut sc.mask, n);
    fit(&mut sc.rest, n);
    // Components of exclusive nodes.
    let comp = &mut sc.comp;
    let size = &mut sc.size;
    for &v in nodes {
        comp[v as usize] = v;
        size[v as usize] = 0;
    }
    fn find(c: &mut [u32], mut x: u32) -> u32 {
        while c[x as usize] != x {
            c[x as usize] = c[c[x as usize] as usize];
            x = c[x as usize];
        }
        x
    }
    for &v in nodes {
        if w[v as usize] == 0 {
            continue;
        }
        for &s in g.succ.row(v as usize) {
            if w[s as usize] > 0 {
                let (a, b) = (find(comp, v), find(comp, s));
                if a != b {
                    comp[a.max(b) as usize] = a.min(b);
                }
            }
        }
    }
    for &v in nodes {
        if w[v as usize] > 0 {
            let r = find(comp, v);
            size[r as usize] += w[v as usize];
        }
    }
    // The STAKE_BITS largest components (ties: lower root), largest first.
    let roots = &mut sc.roots;
    roots.clear();
    roots.extend(
        nodes
            .iter()
            .copied()
            .filter(|&r| w[r as usize] > 0 && comp[r as usize] == r && size[r as usize] > 0),
    );
    let key = |r: &u32| (Reverse(size[*r as usize]), *r);
    if roots.len() > STAKE_BITS {
        roots.select_nth_unstable_by_key(STAKE_BITS - 1, key);
        roots.truncate(STAKE_BITS);
    }
    roots.sort_unstable_by_key(key);
    let bit_of = &mut sc.bit_of;
    for &v in nodes {
        bit_of[v as usize] = u32::MAX;
    }
    for (b, &r) in roots.iter().enumerate() {
        bit_of[r as usize] = b as u32;
    }
    let mask = &mut sc.mask;
    let rest = &mut sc.rest;
    for &v in nodes {
        rest[v as usize] = 0;
    }
    for &v in nodes.iter().rev() {
        let v = v as usize;
        if !alive[v] {
            continue;
        }
        let mut m = 0u64;
        if w[v] > 0 {
            let r = find(comp, v as u32) as usize;
            match bit_of[r] {
                u32::MAX => rest[v] += w[v],
                b => m = 1u64 << b,
            }
        }
        for &s in g.succ.row(v) {
            if alive[s as usize] {
                m |= mask[s as usize];
            }
        }
        mask[v] = m;
        let p = g.parent[v];
        if p != NONE && alive[p as usize] {
            rest[p as usize] += rest[v];
        }
    }
    for &v in nodes {
        let v = v as usize;
        if !alive[v] {
            out[v] = 0;
            continue;
        }
        let mut m = mask[v];
        let mut total = rest[v];
        while m != 0 {
            let b = m.trailing_zeros() as usize;
            total += size[roots[b] as usize];
            m &= m - 1;
        }
        out[v] = total;
    }
}

/// Buffers reused by [`exclusive_stakes`] across refreshes.
#[derive(Default)]
struct Scratch {
    comp: Vec<u32>,
    size: Vec<u64>,
    roots: Vec<u32>,
    bit_of: Vec<u32>,
    mask: Vec<u64>,
    rest: Vec<u64>,
}

/// A non-negative float as an order-preserving integer.
#[inline]
fn ord(x: f64) -> i64 {
    (x.max(0.0).to_bits() >> 1) as i64
}

struct State<'a> {
    region: &'a Region<'a>,
    graphs: &'a [&'a Graph],
    priority: Priority,
    /// Per guard, per node: exclusive tets in its spanning-forest subtree.
    excl_cost: Vec<Vec<u64>>,
    /// Per guard, per alive node: its uncoloured member tets exclusive to the guard (kept up
    /// to date by `merge` and `kill`; 0 for nodes that are no longer alive).
    excl_w: Vec<Vec<u64>>,
    scratch: Scratch,
    /// Per guard: its nodes that were alive at its last refresh, ascending (compacted there).
    alive_nodes: Vec<Vec<u32>>,
    /// Per guard, per node: how many heap entries were pushed for it; an entry is current
    /// only with the latest count (its key is then the node's current key, see `key`).
    stamp: Vec<Vec<u32>>,
    /// Buffers of `kill` and `merge`.
    kill_stack: Vec<u32>,
    touched: Vec<(u32, u32)>,
    others: Vec<(u32, u32)>,
    /// Colour (guard index) per region position.
    colour: Vec<u32>,
    alive: Vec<Vec<bool>>,
    remaining: Vec<Vec<u32>>,
    /// Per region position: the (guard, node) options, guard-ascending.
    opt_offsets: Vec<usize>,
    opts: Vec<(u32, u32)>,
    heap: BinaryHeap<(Key, u32, u32, u32)>,
    /// Live options per region position.
    live: Vec<u32>,
    /// Uncoloured positions with no live option left: they stay uncoloured.
    lost: usize,
    /// Uncoloured tets that became exclusive (one live option) since the last refresh.
    new_exclusive: usize,
    /// Guards that gained exclusive tets since the last refresh.
    dirty: Vec<bool>,
    /// Per region position: the guard of its single live option once it has only one
    /// (`NONE` before).
    only: Vec<u32>,
    /// Every (guard, node) that became ready since the last refresh (a superset of the
    /// current frontier, compacted at each refresh).
    frontier: Vec<(u32, u32)>,
}

impl<'a> State<'a> {
    fn new(region: &'a Region<'a>, graphs: &'a [&'a Graph], priority: Priority) -> State<'a> {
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
        let only: Vec<u32> = (0..n)
            .map(|l| {
                if counts[l + 1] - counts[l] == 1 {
                    opts[counts[l]].0
                } else {
                    NONE
                }
            })
            .collect();
        let mut excl_w: Vec<Vec<u64>> = graphs.iter().map(|g| vec![0; g.n_nodes()]).collect();
        for l in 0..n {
            if counts[l + 1] - counts[l] == 1 {
                let (k, v) = opts[counts[l]];
                excl_w[k as usize][v as usize] += 1;
            }
        }
        State {
            region,
            graphs,
            priority,
            excl_cost: graphs.iter().map(|g| vec![0; g.n_nodes()]).collect(),
            excl_w,
            scratch: Scratch::default(),
            alive_nodes: graphs
                .iter()
                .map(|g| (0..g.n_nodes() as u32).collect())
                .collect(),
            stamp: graphs.iter().map(|g| vec![0; g.n_nodes()]).collect(),
            kill_stack: Vec::new(),
            touched: Vec::new(),
            others: Vec::new(),
            colour: vec![NONE; n],
            alive: graphs.iter().map(|g| vec![true; g.n_nodes()]).collect(),
            remaining: graphs.iter().map(|g| g.n_pred.clone()).collect(),
            live: (0..n).map(|l| (counts[l + 1] - counts[l]) as u32).collect(),
            lost: (0..n).filter(|&l| counts[l + 1] == counts[l]).count(),
            opt_offsets: counts,
            opts,
            heap: BinaryHeap::new(),
            new_exclusive: 0,
            dirty: vec![true; graphs.len()],
            only,
            frontier: Vec::new(),
        }
    }

    /// Recompute the exclusive stakes from the current live options (a tet is exclusive to
    /// `k` when it is uncoloured and `k` is its only live option) and re-key every ready node.
    fn refresh(&mut self) {
        if self.priority != Priority::Exclusive {
            return;
        }
        self.new_exclusive = 0;
        let graphs = self.graphs;
        for (k, g) in graphs.iter().enumerate() {
            if !self.dirty[k] {
                continue;
            }
            self.dirty[k] = false;
            exclusive_stakes(
                g,
                &self.excl_w[k],
                &self.alive[k],
                &self.alive_nodes[k],
                &mut self.scratch,
                &mut self.excl_cost[k],
            );
            let alive = &self.alive[k];
            self.alive_nodes[k].retain(|&v| alive[v as usize]);
        }
        self.heap.clear();
        let mut frontier = std::mem::take(&mut self.frontier);
        frontier.sort_unstable();
        frontier.dedup();
        frontier.retain(|&(k, v)| self.ready(k, v));
        for &(k, v) in &frontier {
            self.push(k, v);
        }
        self.frontier = frontier;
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
        let cost = |j: u32, w: u32| -> u64 {
            match self.priority {
                Priority::Exclusive => self.excl_cost[j as usize][w as usize],
                _ => self.graphs[j as usize].cost[w as usize],
            }
        };
        let mut exclusive = true;
        let mut best_other = 0u64;
        for &t in g.members.row(v as usize) {
            for &(j, w) in self.options(self.pos(t)) {
                if j != k && self.alive[j as usize][w as usize] {
                    exclusive = false;
                    best_other = best_other.max(cost(j, w));
                }
            }
        }
        let c = cost(k, v);
        let near = -ord(g.dist2[v as usize]);
        let (a, b, d) = match self.priority {
            Priority::CostDifference => (c as i64 - best_other as i64, false, c as i64),
            Priority::Distance => (near, false, 0),
            // Equal non-zero stakes: the lower guard index wins consistently (splitting a
            // contested region by distance would cut both guards' exclusive regions).
            Priority::Exclusive => {
                let stake = c > 0 || best_other > 0;
                (
                    c as i64 - best_other as i64,
                    stake,
                    if stake { -(k as i64) } else { near },
                )
            }
        };
        (exclusive, a, b, d, Reverse(k), Reverse(v))
    }

    /// A fresh heap entry for a ready node, with its current key. Every change of a ready
    /// node's key pushes it again (`refresh`, `kill`), so the latest entry is always current.
    fn push(&mut self, k: u32, v: u32) {
        let key = self.key(k, v);
        let s = &mut self.stamp[k as usize][v as usize];
        *s += 1;
        self.heap.push((key, k, v, *s));
        self.frontier.push((k, v));
    }

    /// Whether a popped entry is the latest one of a node that is still ready.
    #[inline]
    fn current(&self, k: u32, v: u32, stamp: u32) -> bool {
        self.ready(k, v) && self.stamp[k as usize][v as usize] == stamp
    }

    #[inline]
    fn ready(&self, k: u32, v: u32) -> bool {
        self.alive[k as usize][v as usize] && self.remaining[k as usize][v as usize] == 0
    }

    /// Kill node `v` of guard `j` and everything depending on it.
    fn kill(&mut self, j: u32, v: u32) {
        let mut stack = std::mem::take(&mut self.kill_stack);
        stack.push(v);
        self.alive[j as usize][v as usize] = false;
        let graphs = self.graphs;
        let mut touched = std::mem::take(&mut self.touched);
        while let Some(x) = stack.pop() {
            let g = &graphs[j as usize];
            self.excl_w[j as usize][x as usize] = 0;
            for &s in g.succ.row(x as usize) {
                if self.alive[j as usize][s as usize] {
                    self.alive[j as usize][s as usize] = false;
                    stack.push(s);
                }
            }
            for &t in g.members.row(x as usize) {
                let l = self.pos(t);
                self.live[l] -= 1;
                if self.colour[l] != NONE {
                    continue;
                }
                if self.live[l] == 0 {
                    self.lost += 1;
                }
                if self.live[l] == 1 {
                    self.new_exclusive += 1;
                    if let Some(&(i, w)) = self.opts[self.opt_offsets[l]..self.opt_offsets[l + 1]]
                        .iter()
                        .find(|&&(i, w)| i != j && self.alive[i as usize][w as usize])
                    {
                        self.dirty[i as usize] = true;
                        self.only[l] = i;
                        self.excl_w[i as usize][w as usize] += 1;
                    }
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
        for &(i, w) in &touched {
            if self.ready(i, w) {
                self.push(i, w);
            }
        }
        touched.clear();
        self.touched = touched;
        self.kill_stack = stack;
    }

    fn merge(&mut self, k: u32, v: u32) {
        let graphs = self.graphs;
        let g = &graphs[k as usize];
        self.alive[k as usize][v as usize] = false;
        self.excl_w[k as usize][v as usize] = 0;
        for &t in g.members.row(v as usize) {
            let l = self.pos(t);
            self.colour[l] = k;
            self.live[l] -= 1;
        }
        let mut others = std::mem::take(&mut self.others);
        for &t in g.members.row(v as usize) {
            let l = self.pos(t);
            others.clear();
            others.extend(
                self.options(l)
                    .iter()
                    .copied()
                    .filter(|&(j, w)| j != k && self.alive[j as usize][w as usize]),
            );
            for &(j, w) in &others {
                if self.alive[j as usize][w as usize] {
                    self.kill(j, w);
                }
            }
        }
        self.others = others;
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
pub(crate) fn grow(region: &Region, graphs: &[Graph], priority: Priority) -> Vec<u32> {
    let refs: Vec<&Graph> = graphs.iter().collect();
    grow_below(region, &refs, priority, usize::MAX).unwrap_or_default()
}

/// [`grow`], given up (`None`) as soon as at least `bound` tets are certain to stay
/// uncoloured (they have no live option left; such tets never get one back), so the result
/// would leave `bound` or more tets over. Otherwise the same colouring as [`grow`].
pub(crate) fn grow_below(
    region: &Region,
    graphs: &[&Graph],
    priority: Priority,
    bound: usize,
) -> Option<Vec<u32>> {
    grow_unless(region, graphs, priority, bound, &AtomicBool::new(false))
}

/// [`grow_below`], also given up (`None`) once `stop` is set (checked at every merge): for a
/// growth computed ahead that another thread finds is not needed.
pub(crate) fn grow_unless(
    region: &Region,
    graphs: &[&Graph],
    priority: Priority,
    bound: usize,
    stop: &AtomicBool,
) -> Option<Vec<u32>> {
    let mut st = State::new(region, graphs, priority);
    if st.lost >= bound {
        return None;
    }
    // 1. One-rings: the roots of each guard's DAG, guards in order.
    for (k, g) in graphs.iter().enumerate() {
        for v in 0..g.n_nodes() {
            if g.n_pred[v] == 0 && st.alive[k][v] {
                st.merge(k as u32, v as u32);
            }
        }
    }
    // 2. Priority merging; the exclusive stakes are refreshed whenever enough tets have
    // newly become exclusive (at most about `REFRESHES` times).
    st.refresh();
    let threshold = (region.tets.len() / REFRESHES).max(32);
    while let Some((_, k, v, stamp)) = st.heap.pop() {
        if !st.current(k, v, stamp) {
            continue;
        }
        st.merge(k, v);
        if st.lost >= bound || stop.load(Ordering::Relaxed) {
            return None;
        }
        if st.new_exclusive >= threshold {
            st.refresh();
        }
    }
    (st.lost < bound).then_some(st.colour)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::decompose::dependency::{self, Context, Rule};
    use crate::decompose::insert::MeshEditor;
    use crate::shapes::kuhn_grid;

    /// An L-shaped block guarded from the tip of one arm: the far end of the other arm is out
    /// of reach. `grow_below` gives up exactly when the growth would leave `bound` or more
    /// tets over, and otherwise returns the same colouring as `grow`.
    #[test]
    fn growth_below_a_bound_is_the_growth_or_nothing() {
        let m = kuhn_grid([6, 6, 1], [0.0; 3], [6.0, 6.0, 1.0], |c| {
            c[0] < 2.0 || c[1] < 2.0
        });
        let ed = MeshEditor::new(&m, m.adjacency().unwrap().neighbors);
        let ctx = Context {
            mesh: &ed.mesh,
            neighbors: &ed.neighbors,
            vertex_tets: None,
        };
        let all: Vec<u32> = (0..m.tets.len() as u32).collect();
        let region = Region {
            tets: &all,
            local: &all,
            allowed: None,
        };
        let guards = [[5.7, 0.43, 0.31], [0.41, 5.3, 0.57]];
        let graphs: Vec<Graph> = guards
            .iter()
            .map(|g| {
                let roots = ed.tets_containing(g);
                dependency::build(&ctx, &region, g, &roots, Rule::Face, true)
            })
            .collect();
        for gs in [&graphs[..1], &graphs[..]] {
            let colour = grow(&region, gs, Priority::Exclusive);
            let left = colour.iter().filter(|&&c| c == NONE).count();
            assert!(colour.iter().any(|&c| c != NONE));
            let gs: Vec<&Graph> = gs.iter().collect();
            let gs = &gs[..];
            if gs.len() == 1 {
                assert!(
                    left > 0,
                    "one guard at an arm's tip cannot take the other arm"
                );
            }
            assert_eq!(grow_below(&region, gs, Priority::Exclusive, left), None);
            assert_eq!(
                grow_below(&region, gs, Priority::Exclusive, left + 1),
                Some(colour.clone())
            );
            if left > 0 {
                assert_eq!(grow_below(&region, gs, Priority::Exclusive, 1), None);
            }
        }
    }
}
