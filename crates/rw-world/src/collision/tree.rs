//! RpCollTree: the collision tree of one world sector or geometry (spec ch27-29 §1.5), its
//! builder (`RpCollisionWorldSectorBuildData`, `RpCollisionGeometryBuildData`), validation
//! (§4.2) and traversal (`RpCollSectorLineIt`, `RpCollSectorBBoxIt`).

use rw_core::types::{BBox, V3d};
use rw_core::world_walk::{bbox_overlap, clip_line_to_bbox};

/// `rpCOLLTREE_USEMAP`: the tree has a remap array.
pub const USEMAP: u32 = 0x01;
/// `rpCOLLSECTOR_CONTENTS_SPLIT`: the child is a split.
pub const CONTENTS_SPLIT: u8 = 0xFF;
/// `rpCOLLSECTOR_CONTENTS_MAXCOUNT`: the most entries one leaf holds.
pub const CONTENTS_MAXCOUNT: u8 = 0xEF;
/// `rpCOLLSECTOR_TYPE_NEG`: set on the left child.
pub const TYPE_NEG: u8 = 0x01;
/// `rpCOLLTREE_MAXDEPTH`.
pub const MAX_DEPTH: usize = 32;
/// `rpCOLLTREE_MIN_POLYGONS_FOR_SPLIT`: no split below this many triangles.
pub const MIN_POLYGONS_FOR_SPLIT: usize = 4;

/// `RpCollSector`: one child of a split.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CollSector {
    /// Axis bits 0x0C (0x00 x, 0x04 y, 0x08 z) and [`TYPE_NEG`] on the left child.
    pub kind: u8,
    /// [`CONTENTS_SPLIT`], or the leaf's entry count (≤ [`CONTENTS_MAXCOUNT`]).
    pub contents: u8,
    /// Split index, or the leaf's first entry (tree order).
    pub index: u16,
    /// Left child: its maximum on the axis; right child: its minimum.
    pub value: f32,
}

impl CollSector {
    /// The axis 0, 1 or 2 (3 for a corrupt value, rejected by [`CollTree::validate`]).
    pub fn axis(&self) -> usize {
        usize::from((self.kind & 0x0C) >> 2)
    }
}

/// `RpCollSplit`: a branch node, 16 bytes in the stream.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CollSplit {
    /// Low child.
    pub left: CollSector,
    /// High child.
    pub right: CollSector,
}

/// `RpCollTree`.
#[derive(Debug, Clone, PartialEq)]
pub struct CollTree {
    /// Flags ([`USEMAP`]), raw.
    pub flags: u32,
    /// The box of all entries.
    pub bbox: BBox,
    /// Number of triangles (= the owner's).
    pub num_entries: u16,
    /// Branch nodes; `splits[0]` is the root. Empty: one leaf holding everything.
    pub splits: Vec<CollSplit>,
    /// `RpCollTreeGetEntryMap`: `map[tree order] = original triangle index` (USEMAP).
    pub map: Option<Vec<u16>>,
}

/// A node reference during traversal.
#[derive(Debug, Clone, Copy)]
enum Node {
    Split(u16),
    Leaf { first: u16, count: u16 },
}

fn child(c: &CollSector) -> Node {
    if c.contents == CONTENTS_SPLIT {
        Node::Split(c.index)
    } else {
        Node::Leaf {
            first: c.index,
            count: u16::from(c.contents),
        }
    }
}

impl CollTree {
    fn root(&self) -> Node {
        if self.splits.is_empty() {
            Node::Leaf {
                first: 0,
                count: self.num_entries,
            }
        } else {
            Node::Split(0)
        }
    }

    /// The original triangle index of tree entry `i`.
    #[inline]
    pub fn entry(&self, i: usize) -> usize {
        match &self.map {
            Some(m) => usize::from(m[i]),
            None => i,
        }
    }

    /// The §4.2 read checks: contents ≤ 0xEF or 0xFF; split indices < numSplits; axes valid;
    /// leaf ranges inside [0, numEntries) covering it exactly once; map entries <
    /// numEntries and a permutation; depth ≤ 32. A tree without splits must fit one leaf of
    /// any size (the whole range).
    pub fn validate(&self) -> Result<(), String> {
        let n = usize::from(self.num_entries);
        if let Some(m) = &self.map {
            if m.len() != n {
                return Err(format!("map has {} entries for {n}", m.len()));
            }
            let mut seen = vec![false; n];
            for &e in m {
                let e = usize::from(e);
                if e >= n || seen[e] {
                    return Err(format!("map entry {e} out of range or repeated"));
                }
                seen[e] = true;
            }
        }
        if self.splits.is_empty() {
            return Ok(());
        }
        let mut covered = vec![false; n];
        let mut visited = vec![false; self.splits.len()];
        let mut stack = vec![(0u16, 1usize)];
        while let Some((s, depth)) = stack.pop() {
            if depth > MAX_DEPTH {
                return Err(format!("tree deeper than {MAX_DEPTH}"));
            }
            let sp = self
                .splits
                .get(usize::from(s))
                .ok_or_else(|| format!("split index {s} out of range"))?;
            if std::mem::replace(&mut visited[usize::from(s)], true) {
                return Err(format!("split {s} reached twice"));
            }
            for c in [&sp.left, &sp.right] {
                if c.axis() > 2 {
                    return Err(format!("split {s} has axis bits {:#x}", c.kind));
                }
                if c.contents == CONTENTS_SPLIT {
                    stack.push((c.index, depth + 1));
                } else if c.contents > CONTENTS_MAXCOUNT {
                    return Err(format!("leaf contents {:#x}", c.contents));
                } else {
                    let (a, b) = (
                        usize::from(c.index),
                        usize::from(c.index) + usize::from(c.contents),
                    );
                    if b > n {
                        return Err(format!("leaf [{a}, {b}) beyond {n} entries"));
                    }
                    for x in &mut covered[a..b] {
                        if std::mem::replace(x, true) {
                            return Err(format!("entry covered twice by leaf [{a}, {b})"));
                        }
                    }
                }
            }
        }
        if let Some(i) = covered.iter().position(|c| !c) {
            return Err(format!("entry {i} is in no leaf"));
        }
        Ok(())
    }

    /// Calls `leaf(first, count)` for every leaf whose box meets `b` (inclusive); `false`
    /// from `leaf` stops. Returns `false` when stopped.
    pub fn for_leaves_in_bbox(&self, b: &BBox, mut leaf: impl FnMut(usize, usize) -> bool) -> bool {
        if !bbox_overlap(&self.bbox, b) {
            return true;
        }
        let mut stack: Vec<(Node, BBox)> = Vec::with_capacity(32);
        stack.push((self.root(), self.bbox));
        while let Some((n, nb)) = stack.pop() {
            match n {
                Node::Leaf { first, count } => {
                    if !leaf(usize::from(first), usize::from(count)) {
                        return false;
                    }
                }
                Node::Split(s) => {
                    let Some(sp) = self.splits.get(usize::from(s)) else {
                        continue;
                    };
                    let a = sp.left.axis().min(2);
                    if b.sup[a] >= sp.right.value {
                        let mut rb = nb;
                        rb.inf[a] = sp.right.value;
                        stack.push((child(&sp.right), rb));
                    }
                    if b.inf[a] <= sp.left.value {
                        let mut lb = nb;
                        lb.sup[a] = sp.left.value;
                        stack.push((child(&sp.left), lb));
                    }
                }
            }
        }
        true
    }

    /// Calls `leaf(first, count, t_enter)` for every leaf whose box (grown by `pad`) meets
    /// the line `start + t·delta`, `t ∈ [t0, *far]`, front to back (near child first).
    /// `leaf` may lower `*far` (a far clip); returning `false` stops. Returns `false` when
    /// stopped.
    pub fn for_leaves_on_line(
        &self,
        start: V3d,
        delta: V3d,
        t0: f32,
        far: &mut f32,
        pad: f32,
        mut leaf: impl FnMut(usize, usize, &mut f32) -> bool,
    ) -> bool {
        let Some((t0, t1)) = clip_line_to_bbox(start, delta, &self.bbox, pad, t0, *far) else {
            return true;
        };
        let mut stack: Vec<(Node, f32, f32)> = Vec::with_capacity(32);
        stack.push((self.root(), t0, t1));
        while let Some((n, a0, a1)) = stack.pop() {
            let a1 = a1.min(*far);
            if a0 > a1 {
                continue;
            }
            match n {
                Node::Leaf { first, count } => {
                    if !leaf(usize::from(first), usize::from(count), far) {
                        return false;
                    }
                }
                Node::Split(s) => {
                    let Some(sp) = self.splits.get(usize::from(s)) else {
                        continue;
                    };
                    let ax = sp.left.axis().min(2);
                    let (s0, d) = (start[ax], delta[ax]);
                    let left = half(s0, d, sp.left.value + pad, true, a0, a1);
                    let right = half(s0, d, sp.right.value - pad, false, a0, a1);
                    let left_near = if d == 0.0 {
                        s0 < 0.5 * (sp.left.value + sp.right.value)
                    } else {
                        d > 0.0
                    };
                    let (near, farc) = if left_near {
                        ((child(&sp.left), left), (child(&sp.right), right))
                    } else {
                        ((child(&sp.right), right), (child(&sp.left), left))
                    };
                    if let Some((x, y)) = farc.1 {
                        stack.push((farc.0, x, y));
                    }
                    if let Some((x, y)) = near.1 {
                        stack.push((near.0, x, y));
                    }
                }
            }
        }
        true
    }
}

/// The part of `[t0, t1]` where `s + t·d <= bound` (`below`) or `>= bound`.
#[inline]
fn half(s: f32, d: f32, bound: f32, below: bool, t0: f32, t1: f32) -> Option<(f32, f32)> {
    if d == 0.0 {
        let inside = if below { s <= bound } else { s >= bound };
        return inside.then_some((t0, t1));
    }
    let t = (bound - s) / d;
    let (a, b) = if below == (d > 0.0) {
        (t0, t1.min(t))
    } else {
        (t0.max(t), t1)
    };
    (a <= b).then_some((a, b))
}

/// A traversal stack that lives on the call stack up to 64 entries (a validated tree needs
/// at most 33) and spills to the heap beyond.
struct Stack<T: Copy> {
    buf: [Option<T>; 64],
    len: usize,
    spill: Vec<T>,
}

impl<T: Copy> Stack<T> {
    fn new() -> Self {
        Stack {
            buf: [None; 64],
            len: 0,
            spill: Vec::new(),
        }
    }
    #[inline]
    fn push(&mut self, v: T) {
        if self.len < 64 {
            self.buf[self.len] = Some(v);
            self.len += 1;
        } else {
            self.spill.push(v);
        }
    }
    #[inline]
    fn pop(&mut self) -> Option<T> {
        if let Some(v) = self.spill.pop() {
            return Some(v);
        }
        if self.len == 0 {
            return None;
        }
        self.len -= 1;
        self.buf[self.len]
    }
}

/// The entry parameter of the line `start + t·delta`, `t ∈ [a0, a1]`, into `b` grown by
/// `pad` (`inv = 1/delta`), or `None` when it misses: the child test of the tight-box line
/// walk ([`CollTree::for_leaves_on_line_bounded`]), shared with the accelerated query so
/// that both order children identically. An axis with delta 0 is a containment test.
#[inline]
pub(crate) fn line_enter(
    b: &BBox,
    start: V3d,
    delta: V3d,
    inv: V3d,
    pad: f32,
    a0: f32,
    a1: f32,
) -> Option<f32> {
    let lo = (b.inf - V3d::splat(pad) - start) * inv;
    let hi = (b.sup + V3d::splat(pad) - start) * inv;
    let tmin = lo.min(hi);
    let tmax = lo.max(hi);
    let mut e = a0;
    let mut x = a1;
    for k in 0..3 {
        if delta[k] == 0.0 {
            if start[k] < b.inf[k] - pad || start[k] > b.sup[k] + pad {
                return None;
            }
        } else {
            e = e.max(tmin[k]);
            x = x.min(tmax[k]);
        }
    }
    (e <= x).then_some(e)
}

/// Per-triangle build input.
struct Item {
    lo: V3d,
    hi: V3d,
    centre: V3d,
    index: u16,
}

/// `RpCollisionWorldSectorBuildData` / `RpCollisionGeometryBuildData`'s tree builder: a
/// median split on the longest centroid axis, leaves of at most
/// [`MIN_POLYGONS_FOR_SPLIT`] triangles (never more than [`CONTENTS_MAXCOUNT`]); each child's
/// value is widened to hold its triangles. Returns `None` for 0 or more than 65535
/// triangles, or an index past `vertices`.
pub fn build(vertices: &[V3d], triangles: &[[u16; 3]]) -> Option<CollTree> {
    let n = triangles.len();
    if n == 0 || n > usize::from(u16::MAX) {
        return None;
    }
    let mut items = Vec::with_capacity(n);
    for (i, t) in triangles.iter().enumerate() {
        let p = [
            *vertices.get(usize::from(t[0]))?,
            *vertices.get(usize::from(t[1]))?,
            *vertices.get(usize::from(t[2]))?,
        ];
        let lo = p[0].min(p[1]).min(p[2]);
        let hi = p[0].max(p[1]).max(p[2]);
        items.push(Item {
            lo,
            hi,
            centre: (lo + hi) * 0.5,
            index: i as u16,
        });
    }
    let mut bbox = BBox {
        sup: items[0].hi,
        inf: items[0].lo,
    };
    for it in &items {
        bbox.sup = bbox.sup.max(it.hi);
        bbox.inf = bbox.inf.min(it.lo);
    }
    let mut splits = Vec::new();
    if n > MIN_POLYGONS_FOR_SPLIT {
        build_split(&mut items, 0, &mut splits, 1);
    }
    Some(CollTree {
        flags: USEMAP,
        bbox,
        num_entries: n as u16,
        splits,
        map: Some(items.iter().map(|i| i.index).collect()),
    })
}

/// Builds the split for `items` (which start at tree entry `first`); returns its index.
fn build_split(items: &mut [Item], first: usize, splits: &mut Vec<CollSplit>, depth: usize) -> u16 {
    let me = splits.len();
    let blank = CollSector {
        kind: 0,
        contents: 0,
        index: 0,
        value: 0.0,
    };
    splits.push(CollSplit {
        left: blank,
        right: blank,
    });
    let (mut clo, mut chi) = (items[0].centre, items[0].centre);
    for it in items.iter() {
        clo = clo.min(it.centre);
        chi = chi.max(it.centre);
    }
    let ext = chi - clo;
    let axis = if ext.x >= ext.y && ext.x >= ext.z {
        0
    } else if ext.y >= ext.z {
        1
    } else {
        2
    };
    let mid = items.len() / 2;
    items.select_nth_unstable_by(mid, |a, b| a.centre[axis].total_cmp(&b.centre[axis]));
    let (l, r) = items.split_at_mut(mid);
    let lv = l
        .iter()
        .map(|i| i.hi[axis])
        .fold(f32::NEG_INFINITY, f32::max);
    let rv = r.iter().map(|i| i.lo[axis]).fold(f32::INFINITY, f32::min);
    let kind = (axis as u8) << 2;
    let mut make = |part: &mut [Item], start: usize, value: f32, neg: bool| {
        let leaf = part.len() <= MIN_POLYGONS_FOR_SPLIT
            || (depth >= MAX_DEPTH - 1 && part.len() <= usize::from(CONTENTS_MAXCOUNT));
        let (contents, index) = if leaf {
            (part.len() as u8, start as u16)
        } else {
            (CONTENTS_SPLIT, build_split(part, start, splits, depth + 1))
        };
        CollSector {
            kind: kind | if neg { TYPE_NEG } else { 0 },
            contents,
            index,
            value,
        }
    };
    let left = make(l, first, lv, true);
    let right = make(r, first + mid, rv, false);
    splits[me] = CollSplit { left, right };
    me as u16
}

/// Tight boxes of both children of every split (not streamed): what a prepared query
/// ([`super::CollisionWorld`]) walks instead of the one-value-per-child planes of the stream
/// format, so that it culls on every axis. Same answers: every triangle lies in its leaf's
/// tight box, which lies in every ancestor's.
pub type SplitBounds = Vec<[BBox; 2]>;

const EMPTY: BBox = BBox {
    sup: V3d::splat(f32::NEG_INFINITY),
    inf: V3d::splat(f32::INFINITY),
};

fn union(a: &BBox, b: &BBox) -> BBox {
    BBox {
        sup: a.sup.max(b.sup),
        inf: a.inf.min(b.inf),
    }
}

impl CollTree {
    /// The tight [`SplitBounds`] of this tree over `vertices` / `triangles` (its owner's;
    /// entries whose indices are out of range add nothing).
    pub fn split_bounds(&self, vertices: &[V3d], triangles: &[[u16; 3]]) -> SplitBounds {
        let mut out = vec![[EMPTY; 2]; self.splits.len()];
        if self.splits.is_empty() {
            return out;
        }
        let leaf_box = |first: usize, count: usize| {
            let mut b = EMPTY;
            for e in first..first + count {
                let i = match &self.map {
                    Some(m) => m.get(e).map(|&x| usize::from(x)),
                    None => Some(e),
                };
                let Some(t) = i.and_then(|i| triangles.get(i)) else {
                    continue;
                };
                for &k in t {
                    if let Some(&v) = vertices.get(usize::from(k)) {
                        b.sup = b.sup.max(v);
                        b.inf = b.inf.min(v);
                    }
                }
            }
            b
        };
        // Post-order over a validated tree (each split reached once, depth ≤ 32).
        let mut stack = vec![(0u16, false)];
        let mut seen = vec![false; self.splits.len()];
        while let Some((s, done)) = stack.pop() {
            let si = usize::from(s);
            let Some(sp) = self.splits.get(si) else {
                continue;
            };
            if !done {
                if std::mem::replace(&mut seen[si], true) {
                    continue;
                }
                stack.push((s, true));
                for c in [&sp.left, &sp.right] {
                    if c.contents == CONTENTS_SPLIT {
                        stack.push((c.index, false));
                    }
                }
                continue;
            }
            let mut b = [EMPTY; 2];
            for (k, c) in [&sp.left, &sp.right].into_iter().enumerate() {
                b[k] = if c.contents == CONTENTS_SPLIT {
                    out.get(usize::from(c.index))
                        .map_or(EMPTY, |x| union(&x[0], &x[1]))
                } else {
                    leaf_box(usize::from(c.index), usize::from(c.contents))
                };
            }
            out[si] = b;
        }
        out
    }

    /// [`Self::for_leaves_in_bbox`] over tight [`SplitBounds`].
    pub fn for_leaves_in_bbox_bounded(
        &self,
        bounds: &[[BBox; 2]],
        b: &BBox,
        mut leaf: impl FnMut(usize, usize) -> bool,
    ) -> bool {
        if !bbox_overlap(&self.bbox, b) {
            return true;
        }
        let mut stack: Stack<Node> = Stack::new();
        stack.push(self.root());
        while let Some(n) = stack.pop() {
            match n {
                Node::Leaf { first, count } => {
                    if !leaf(usize::from(first), usize::from(count)) {
                        return false;
                    }
                }
                Node::Split(s) => {
                    let (Some(sp), Some(bb)) =
                        (self.splits.get(usize::from(s)), bounds.get(usize::from(s)))
                    else {
                        continue;
                    };
                    if bbox_overlap(&bb[1], b) {
                        stack.push(child(&sp.right));
                    }
                    if bbox_overlap(&bb[0], b) {
                        stack.push(child(&sp.left));
                    }
                }
            }
        }
        true
    }

    /// [`Self::for_leaves_on_line`] over tight [`SplitBounds`]: at each split the child the
    /// line enters first is visited first.
    #[allow(clippy::too_many_arguments)]
    pub fn for_leaves_on_line_bounded(
        &self,
        bounds: &[[BBox; 2]],
        start: V3d,
        delta: V3d,
        t0: f32,
        far: &mut f32,
        pad: f32,
        mut leaf: impl FnMut(usize, usize, &mut f32) -> bool,
    ) -> bool {
        let Some((t0, _)) = clip_line_to_bbox(start, delta, &self.bbox, pad, t0, *far) else {
            return true;
        };
        let inv = V3d::ONE / delta;
        let enter = |b: &BBox, a0: f32, a1: f32| line_enter(b, start, delta, inv, pad, a0, a1);
        let mut stack: Stack<(Node, f32)> = Stack::new();
        stack.push((self.root(), t0));
        while let Some((n, te)) = stack.pop() {
            if te > *far {
                continue;
            }
            match n {
                Node::Leaf { first, count } => {
                    if !leaf(usize::from(first), usize::from(count), far) {
                        return false;
                    }
                }
                Node::Split(s) => {
                    let (Some(sp), Some(bb)) =
                        (self.splits.get(usize::from(s)), bounds.get(usize::from(s)))
                    else {
                        continue;
                    };
                    let l = enter(&bb[0], t0, *far);
                    let r = enter(&bb[1], t0, *far);
                    match (l, r) {
                        (Some(a), Some(b)) => {
                            if a <= b {
                                stack.push((child(&sp.right), b));
                                stack.push((child(&sp.left), a));
                            } else {
                                stack.push((child(&sp.left), a));
                                stack.push((child(&sp.right), b));
                            }
                        }
                        (Some(a), None) => stack.push((child(&sp.left), a)),
                        (None, Some(b)) => stack.push((child(&sp.right), b)),
                        (None, None) => {}
                    }
                }
            }
        }
        true
    }
}
