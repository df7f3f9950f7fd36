//! RpHAnim playback (User Guide Volume II §18.3–18.5): a hierarchy's current animation
//! (`RpHAnimHierarchy` `currentAnim`, an `RtAnimInterpolator` of `RpHAnimInterpFrame`s) and the
//! matrix update it drives (`RpHAnimHierarchyUpdateMatrices`).
//!
//! [`HierarchyAnim`] is the `currentAnim` of one hierarchy or sub-hierarchy, with the
//! `RpHAnimHierarchy…` functions that work on it: set/get the animation, add/sub/set the time
//! (the standard scheme's fast path for type 1 animations), callbacks, blends, delta addition,
//! sub-hierarchy blends and the matrix update honouring the hierarchy's flags. A hierarchy read
//! from a clump lives in its frame's extension, which must be shareable between threads, while
//! an interpolator owns `FnMut` callbacks; so the playback state is kept next to the hierarchy
//! rather than inside it, and the operations that need the hierarchy take it as an argument
//! (as [`SubHierarchy`] does).
//!
//! Underneath is a pure job, [`PoseJob`]: interpolated frames → local matrices
//! (`RpHAnimKeyFrameApply`) → world matrices over precomputed parent indices, with no
//! allocation per pose.
//!
//! ```
//! use std::sync::Arc;
//! use glam::{Quat, Vec3};
//! use rw_anim::anim::Animation;
//! use rw_anim::hanim::{self, Hierarchy, HierarchyAnim};
//! use rw_anim::stdkey::{StdKey, StdKeyScheme};
//! use rw_core::frame::Frames;
//!
//! // A two-bone chain whose child moves from x = 1 to x = 3 in 2 seconds.
//! let flags = hanim::node_flags_from_parents(&[-1, 0]).unwrap();
//! let mut h = Hierarchy::create(2, Some(&flags), Some(&[1, 2]), 0, 36).unwrap();
//! let key = |x: f32| StdKey { q: Quat::IDENTITY, t: Vec3::new(x, 0.0, 0.0) };
//! let anim = Animation::from_tracks(
//!     Arc::new(StdKeyScheme),
//!     vec![vec![(0.0, key(10.0)), (2.0, key(10.0))], vec![(0.0, key(1.0)), (2.0, key(3.0))]],
//!     0,
//! )
//! .unwrap();
//! let mut play = HierarchyAnim::new(&h).unwrap();
//! play.set_current_anim(Arc::new(anim)).unwrap();
//! play.add_anim_time(1.0).unwrap();
//! play.update_matrices(&mut h, &mut Frames::new()).unwrap();
//! assert_eq!(h.matrix_array().unwrap()[1].pos, Vec3::new(12.0, 0.0, 0.0));
//! ```

use std::sync::Arc;

use glam::{Affine3A, Mat3A, Vec3A, Vec4};
use rw_core::error::{Error, Result};
use rw_core::frame::{FrameId, Frames};
use rw_core::types::{RwMatrix, MATRIX_TYPE_MASK, MATRIX_TYPE_ORTHONORMAL};

use super::sub::SubHierarchy;
use super::update::{self, parent_indices};
use super::{flags, Hierarchy, NodeInfo};
use crate::anim::{
    AnimRegistry, Animation, CallbackAction, Interpolator, Operand, PlayableAnimation,
};
use crate::cmpkey::CmpKeyScheme;
use crate::stdkey::{HAnimInterpFrame, StdKeyScheme};

/// The interpolator type of RpHAnim (`RpHAnimHierarchy` `currentAnim`): an `RtAnimInterpolator`
/// of `RpHAnimInterpFrame`s, which both the standard and the compressed scheme produce.
pub type HAnimInterpolator = Interpolator<HAnimInterpFrame>;

/// Parent index of a node whose parent is the initial parent matrix.
const ROOT: u32 = u32::MAX;

/// The pure pose job of `RpHAnimHierarchyUpdateMatrices`: interpolated frames → local matrices
/// (`RpHAnimKeyFrameApply`: `RtQuatUnitConvertToMatrix(q)` and `pos = t`) → world matrices
/// (`M[i] = local[i] × M[parent[i]]`, the initial parent for the roots).
///
/// The parent of every node is worked out once, from the push/pop flags, when the job is
/// made (the matrix stack walk of R-HT-2, so the results are those of the stack), and so is
/// an order of the nodes by depth, which puts nodes that do not depend on each other side by
/// side. A pose then is one pass over the nodes into a buffer the job owns (no allocation;
/// on x86-64 CPUs with AVX and FMA, detected at run time, the pass fuses each row's
/// multiply-adds, see below),
/// the parent's matrix read by index (the initial parent sits after the nodes), each local
/// rotation computed as three vectors (diagonal, sums and differences of the off-diagonal
/// products) and multiplied with SIMD rows. The arithmetic is RenderWare's
/// row-vector product with the same operations in the same order as `RwMatrixMultiply`
/// ([`RwMatrix::multiply`]) on the local matrices of [`crate::stdkey::apply`], so the
/// portable pass ([`PoseJob::run_portable`]) gives bit for bit the matrices of
/// [`Hierarchy::update_matrices`] with those local matrices; the AVX + FMA pass rounds each
/// row's multiply-adds once instead of twice and is within 1e-6 of each matrix's largest
/// element of them. Only the type flags differ: they follow `RwMatrixMultiply`'s rule (the type bits
/// both factors claim; local matrices claim orthonormal, as `RtQuatUnitConvertToMatrix`
/// does) instead of being recomputed from the rows.
#[derive(Debug, Clone)]
pub struct PoseJob {
    node_flags: Vec<u32>,
    parents: Vec<u32>,
    /// The nodes by depth (then index): every parent before its children, and the nodes of
    /// one depth — independent of each other — side by side.
    /// `[node, parent slot]` in that order (the parent slot of a root is the initial
    /// parent's, after the nodes).
    steps: Steps,
    world: Vec<Affine3A>,
    world_flags: u32,
}

/// The steps of a [`PoseJob`] pass, `[node, parent slot]`, checked when made: every node
/// is below `n` and every parent slot at most `n` (slot `n` holds the initial parent).
#[derive(Debug, Clone)]
pub(super) struct Steps {
    steps: Vec<[u32; 2]>,
    n: usize,
}

impl Steps {
    /// The steps, or none if one is out of range (which [`PoseJob::new`] never makes).
    fn new(steps: Vec<[u32; 2]>, n: usize) -> Steps {
        let ok = steps
            .iter()
            .all(|&[i, p]| (i as usize) < n && (p as usize) <= n);
        Steps {
            steps: if ok { steps } else { Vec::new() },
            n,
        }
    }

    /// The steps; each `[node, parent]` has `node < n` and `parent ≤ n`.
    pub(super) fn as_slice(&self) -> &[[u32; 2]] {
        &self.steps
    }

    /// The node count.
    pub(super) fn n(&self) -> usize {
        self.n
    }
}

/// `local × parent` for one node: the local rotation of `RtQuatUnitConvertToMatrix` (its nine
/// elements as three vectors: the diagonal, and the sums and differences of the off-diagonal
/// products), then glam's `parent * local` — the products and sums, in the same order, of
/// `RwMatrixMultiply`. Doubling is exact, so every element equals the scalar formula's
/// ([`crate::stdkey::apply`]) bit for bit.
#[inline(always)]
fn compose(parent: &Affine3A, f: &HAnimInterpFrame) -> Affine3A {
    let q = Vec3A::from(Vec4::from(f.q).truncate());
    let w = Vec3A::splat(f.q.w);
    let q2 = q + q;
    // (xx, yy, zz), (xy, yz, zx), (wx, wy, wz).
    let sq = q * q2;
    let cross = q * Vec3A::new(q2.y, q2.z, q2.x);
    let wq = w * q2;
    // 1 − (yy + zz), 1 − (xx + zz), 1 − (xx + yy).
    let diag = Vec3A::ONE - (Vec3A::new(sq.y, sq.x, sq.x) + Vec3A::new(sq.z, sq.z, sq.y));
    let wzxy = Vec3A::new(wq.z, wq.x, wq.y);
    // (xy + wz, yz + wx, zx + wy) and (xy − wz, yz − wx, zx − wy).
    let plus = cross + wzxy;
    let minus = cross - wzxy;
    let (px, py, pz) = (
        parent.matrix3.x_axis,
        parent.matrix3.y_axis,
        parent.matrix3.z_axis,
    );
    let s = Vec3A::splat;
    // right = (1 − (yy+zz), xy + wz, zx − wy), up = (xy − wz, 1 − (xx+zz), yz + wx),
    // at = (zx + wy, yz − wx, 1 − (xx+yy)).
    let right = px * s(diag.x) + py * s(plus.x) + pz * s(minus.z);
    let up = px * s(minus.x) + py * s(diag.y) + pz * s(plus.y);
    let at = px * s(plus.z) + py * s(minus.y) + pz * s(diag.z);
    let t = f.t;
    Affine3A {
        matrix3: Mat3A::from_cols(right, up, at),
        translation: px * s(t.x) + py * s(t.y) + pz * s(t.z) + parent.translation,
    }
}

#[inline(always)]
pub(super) fn to_rw(a: &Affine3A, flags: u32) -> RwMatrix {
    RwMatrix {
        right: a.matrix3.x_axis.into(),
        up: a.matrix3.y_axis.into(),
        at: a.matrix3.z_axis.into(),
        pos: a.translation.into(),
        flags,
    }
}

impl PoseJob {
    /// A job for nodes with these push/pop flags (a hierarchy's or a sub-hierarchy's
    /// `pNodeInfo[i].flags`). Errors as [`super::check_topology`]: a POP of an empty matrix
    /// stack before the last node.
    pub fn new(node_flags: &[u32]) -> Result<PoseJob> {
        let parents: Vec<u32> = parent_indices(node_flags)?
            .into_iter()
            .map(|p| p.map_or(ROOT, |p| p as u32))
            .collect();
        let mut depth = vec![0u32; parents.len()];
        for i in 0..parents.len() {
            if let Some(&d) = depth.get(parents[i] as usize) {
                depth[i] = d + 1;
            }
        }
        let mut order: Vec<u32> = (0..parents.len() as u32).collect();
        order.sort_by_key(|&i| (depth[i as usize], i));
        let n = parents.len() as u32;
        let parents: Vec<u32> = parents
            .into_iter()
            .map(|p| if p == ROOT { n } else { p })
            .collect();
        let steps = Steps::new(
            order.iter().map(|&i| [i, parents[i as usize]]).collect(),
            parents.len(),
        );
        Ok(PoseJob {
            node_flags: node_flags.to_vec(),
            parents,
            steps,
            world: vec![Affine3A::IDENTITY; node_flags.len() + 1],
            world_flags: MATRIX_TYPE_ORTHONORMAL,
        })
    }

    /// A job for the nodes of `hierarchy` (the topology `RpHAnimHierarchyUpdateMatrices`
    /// walks).
    pub fn for_hierarchy(hierarchy: &Hierarchy) -> Result<PoseJob> {
        let f: Vec<u32> = hierarchy.nodes().iter().map(|n| n.flags).collect();
        PoseJob::new(&f)
    }

    /// The number of nodes (`numNodes` of the hierarchy or sub-hierarchy).
    pub fn num_nodes(&self) -> usize {
        self.parents.len()
    }

    /// The push/pop flags the job was made for (`pNodeInfo[i].flags`).
    pub fn node_flags(&self) -> &[u32] {
        &self.node_flags
    }

    /// The parent node of node `i` as the matrix stack of `RpHAnimHierarchyUpdateMatrices`
    /// sees it (`None`: the initial parent matrix; also `None` past the last node).
    pub fn parent(&self, i: usize) -> Option<usize> {
        self.parents
            .get(i)
            .map(|&p| p as usize)
            .filter(|&p| p < self.parents.len())
    }

    /// Runs the job (the work of `RpHAnimHierarchyUpdateMatrices`): the local matrix of every
    /// frame (`RpHAnimKeyFrameApply`), then `M[i] = local[i] × M[parent]` from the initial
    /// parent matrix `parent`. The results stay in the job ([`PoseJob::world_matrix`],
    /// [`PoseJob::world`]) and are also written to `out` if given. Errors, before anything
    /// changes: `frames` or `out` of another length than the nodes.
    ///
    /// On x86-64 CPUs with AVX and FMA (detected at run time) the pass runs with fused
    /// multiply-adds: the results of [`PoseJob::run_portable`] to within 1e-6 of each
    /// matrix's largest element, not bit for bit.
    pub fn run(
        &mut self,
        frames: &[HAnimInterpFrame],
        parent: &RwMatrix,
        out: Option<&mut [RwMatrix]>,
    ) -> Result<()> {
        self.run_with(frames, parent, out, true)
    }

    /// [`PoseJob::run`] without the CPU-specific pass: what CPUs without AVX run.
    pub fn run_portable(
        &mut self,
        frames: &[HAnimInterpFrame],
        parent: &RwMatrix,
        out: Option<&mut [RwMatrix]>,
    ) -> Result<()> {
        self.run_with(frames, parent, out, false)
    }

    fn run_with(
        &mut self,
        frames: &[HAnimInterpFrame],
        parent: &RwMatrix,
        mut out: Option<&mut [RwMatrix]>,
        cpu_specific: bool,
    ) -> Result<()> {
        let n = self.parents.len();
        if frames.len() != n || out.as_ref().is_some_and(|o| o.len() != n) {
            return Err(Error::usage(format!(
                "RpHAnimHierarchyUpdateMatrices: {} frames and {} outputs for {n} nodes",
                frames.len(),
                out.as_ref().map_or(n, |o| o.len())
            )));
        }
        let flags = parent.flags & MATRIX_TYPE_MASK & MATRIX_TYPE_ORTHONORMAL;
        self.world_flags = flags;
        // The initial parent sits after the nodes, where the roots' parent index points.
        if let Some(slot) = self.world.get_mut(n) {
            *slot = parent.to_affine();
        }
        #[cfg(target_arch = "x86_64")]
        if cpu_specific
            && super::pose_avx::pass(
                &self.steps,
                &mut self.world,
                frames,
                out.as_deref_mut(),
                flags,
            )
        {
            return Ok(());
        }
        #[cfg(not(target_arch = "x86_64"))]
        let _ = cpu_specific;
        match out {
            Some(out) => self.pass(frames, |i, w| {
                if let Some(o) = out.get_mut(i) {
                    *o = to_rw(w, flags);
                }
            }),
            None => self.pass(frames, |_, _| {}),
        }
        Ok(())
    }

    /// One pass over the nodes in [`PoseJob`]'s order; `emit` sees each world matrix.
    #[inline(always)]
    fn pass(&mut self, frames: &[HAnimInterpFrame], mut emit: impl FnMut(usize, &Affine3A)) {
        let world = &mut self.world[..];
        for &[i, pi] in self.steps.as_slice() {
            let i = i as usize;
            let (Some(p), Some(f)) = (world.get(pi as usize), frames.get(i)) else {
                continue;
            };
            let w = compose(p, f);
            emit(i, &w);
            if let Some(slot) = world.get_mut(i) {
                *slot = w;
            }
        }
    }

    /// The world matrix of node `i` from the last [`PoseJob::run`] (what
    /// `RpHAnimHierarchyGetMatrixArray` holds after `RpHAnimHierarchyUpdateMatrices`; identity
    /// before the first run).
    pub fn world_matrix(&self, i: usize) -> Option<RwMatrix> {
        self.world().get(i).map(|w| to_rw(w, self.world_flags))
    }

    /// The world transforms of the last [`PoseJob::run`] (the matrix array of
    /// `RpHAnimHierarchyUpdateMatrices`) as glam affine transforms (columns right, up, at;
    /// translation pos, see [`RwMatrix::to_affine`]).
    pub fn world(&self) -> &[Affine3A] {
        &self.world[..self.parents.len()]
    }
}

/// Which nodes a [`HierarchyAnim`] animates: a whole hierarchy, or the branch of a
/// sub-hierarchy (`start .. start + n` of its parent).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Target {
    Main,
    Sub { start: usize },
}

/// `RpHAnimHierarchy` `currentAnim`: the `RtAnimInterpolator` a hierarchy (or sub-hierarchy)
/// plays its animation with, and the pose job that turns its interpolated frames into the
/// hierarchy's matrices.
///
/// Made for one hierarchy ([`HierarchyAnim::new`], `RpHAnimHierarchyCreate`'s
/// `RtAnimInterpolatorCreate(numNodes, maxKeyFrameSize)`) or one sub-hierarchy
/// ([`HierarchyAnim::for_sub_hierarchy`], `RtAnimInterpolatorCreateSubInterpolator`), and
/// used with it: [`HierarchyAnim::update_matrices`] checks that the hierarchy has the node
/// topology it was made for.
///
/// The time functions change only the interpolated frames; the hierarchy's matrices and
/// frames change only in [`HierarchyAnim::update_matrices`] (R-HT-7).
#[derive(Debug)]
pub struct HierarchyAnim {
    interp: HAnimInterpolator,
    job: PoseJob,
    target: Target,
}

impl<'a> From<&'a HierarchyAnim> for Operand<'a, HAnimInterpFrame> {
    /// The hierarchy's `currentAnim` as an input of a node-wise operation
    /// (`RpHAnimHierarchyBlend` and friends).
    fn from(h: &'a HierarchyAnim) -> Self {
        Operand::Other(&h.interp)
    }
}

impl HierarchyAnim {
    /// The `currentAnim` `RpHAnimHierarchyCreate` (and `RpHAnimHierarchyCreateFromHierarchy`,
    /// and the stream reader) gives a hierarchy: `RtAnimInterpolatorCreate(numNodes,
    /// maxKeyFrameSize)` — no animation, time 0, no callbacks, identity frames. Errors: flags
    /// that pop an empty matrix stack before the last node.
    pub fn new(hierarchy: &Hierarchy) -> Result<HierarchyAnim> {
        Ok(HierarchyAnim {
            interp: Interpolator::new(hierarchy.num_nodes(), hierarchy.max_keyframe_size()),
            job: PoseJob::for_hierarchy(hierarchy)?,
            target: Target::Main,
        })
    }

    /// The `currentAnim` `RpHAnimHierarchyCreateSubHierarchy` gives a sub-hierarchy:
    /// `RtAnimInterpolatorCreateSubInterpolator(parent->currentAnim, startNode, numNodes,
    /// maxKeyFrameSize)`, for the nodes of `sub` in `parent` (its own frames, nothing shared
    /// with `parent_anim`, R-SUB-1). Errors: `sub` is not a branch of `parent`, or
    /// `parent_anim` was not made for `parent`.
    pub fn for_sub_hierarchy(
        parent_anim: &HierarchyAnim,
        sub: &SubHierarchy,
        parent: &Hierarchy,
    ) -> Result<HierarchyAnim> {
        if parent_anim.target != Target::Main {
            return Err(Error::usage(
                "RpHAnimHierarchyCreateSubHierarchy: the parent animation belongs to a \
                 sub-hierarchy",
            ));
        }
        parent_anim.check_nodes(parent.nodes(), "RpHAnimHierarchyCreateSubHierarchy")?;
        let nodes = sub.nodes(parent)?;
        let f: Vec<u32> = nodes.iter().map(|n| n.flags).collect();
        Ok(HierarchyAnim {
            interp: parent_anim.interp.create_sub(
                sub.start_node(),
                sub.num_nodes(),
                Some(sub.max_keyframe_size()),
            )?,
            job: PoseJob::new(&f)?,
            target: Target::Sub {
                start: sub.start_node(),
            },
        })
    }

    /// The interpolator (`RpHAnimHierarchy` `currentAnim`), for the RtAnim functions not
    /// wrapped here and for reading the interpolated frames (`rtANIMGETINTERPFRAME`).
    pub fn interpolator(&self) -> &HAnimInterpolator {
        &self.interp
    }

    /// The interpolator, mutably (procedural changes of the interpolated frames, §17.7.2).
    pub fn interpolator_mut(&mut self) -> &mut HAnimInterpolator {
        &mut self.interp
    }

    /// The pose job of `RpHAnimHierarchyUpdateMatrices` (the world matrices of the last
    /// update).
    pub fn job(&self) -> &PoseJob {
        &self.job
    }

    /// `numNodes`.
    pub fn num_nodes(&self) -> usize {
        self.interp.num_nodes()
    }

    /// Whether this is a sub-hierarchy's animation (`isSubInterpolator`).
    pub fn is_sub_hierarchy(&self) -> bool {
        matches!(self.target, Target::Sub { .. })
    }

    /// `rtANIMGETINTERPFRAME(hierarchy->currentAnim, i)` for every node.
    pub fn frames(&self) -> &[HAnimInterpFrame] {
        self.interp.frames()
    }

    /// `RpHAnimHierarchySetCurrentAnim(hierarchy, anim)`: plays `anim` from time 0
    /// (`RtAnimInterpolatorSetCurrentAnim` on `currentAnim`). Fails, changing nothing, when
    /// the scheme's frames are larger than the hierarchy's `maxKeyFrameSize` or the keyframes
    /// do not fit the node count.
    pub fn set_current_anim(
        &mut self,
        anim: Arc<dyn PlayableAnimation<HAnimInterpFrame>>,
    ) -> Result<()> {
        self.interp.set_current_anim(anim)
    }

    /// `RpHAnimHierarchyGetCurrentAnim(hierarchy)`.
    pub fn current_anim(&self) -> Option<&Arc<dyn PlayableAnimation<HAnimInterpFrame>>> {
        self.interp.current_anim()
    }

    /// `RpHAnimHierarchyAddAnimTime(hierarchy, dt)`: plays forward by `dt ≥ 0`
    /// (`RtAnimInterpolatorAddAnimTime`), through the standard scheme's fast path
    /// (`RpHAnimHierarchyStdKeyFrameAddAnimTime`, keyframe access compiled in) when the
    /// animation has standard keyframes (type 1), likewise for compressed keyframes (type 2);
    /// other schemes take the general path, with the same results.
    pub fn add_anim_time(&mut self, dt: f32) -> Result<()> {
        let compressed = self
            .interp
            .current_anim()
            .is_some_and(|a| a.as_any().is::<Animation<CmpKeyScheme>>());
        if compressed {
            self.interp.add_anim_time_as::<CmpKeyScheme>(dt)
        } else {
            self.interp.add_anim_time_as::<StdKeyScheme>(dt)
        }
    }

    /// `RpHAnimHierarchyHAnimKeyFrameAddAnimTime(hierarchy, dt)`: RenderWare's "optimised"
    /// standard-keyframe name, an alias of [`HierarchyAnim::add_anim_time`] (which already
    /// takes the fast path for type 1).
    pub fn hanim_key_frame_add_anim_time(&mut self, dt: f32) -> Result<()> {
        self.add_anim_time(dt)
    }

    /// `RpHAnimHierarchySubAnimTime(hierarchy, dt)`: plays backward by `dt ≥ 0`
    /// (`RtAnimInterpolatorSubAnimTime`).
    pub fn sub_anim_time(&mut self, dt: f32) -> Result<()> {
        self.interp.sub_anim_time(dt)
    }

    /// `RpHAnimHierarchySetCurrentAnimTime(hierarchy, time)`
    /// (`RtAnimInterpolatorSetCurrentTime`): adds or subtracts the difference to the current
    /// time; a time outside `[0, duration]` wraps (and calls the loop callback).
    pub fn set_current_anim_time(&mut self, time: f32) -> Result<()> {
        self.interp.set_current_time(time)
    }

    /// `currentAnim->currentTime`.
    pub fn current_time(&self) -> f32 {
        self.interp.current_time()
    }

    /// `RpHAnimHierarchySetKeyFrameCallBacks(hierarchy, typeID)`: installs a registered
    /// scheme's frame callbacks without an animation (`RtAnimInterpolatorSetKeyFrameCallBacks`),
    /// so the hierarchy can be the output of a blend.
    pub fn set_key_frame_callbacks(&mut self, registry: &AnimRegistry, type_id: i32) -> Result<()> {
        self.interp.set_key_frame_callbacks(registry, type_id)
    }

    /// `RpHAnimHierarchySetAnimCallBack(hierarchy, cb, time, data)`: calls `cb` with the
    /// hierarchy's interpolator when an update crosses `time`.
    pub fn set_anim_callback(
        &mut self,
        time: f32,
        cb: impl FnMut(&mut HAnimInterpolator) -> CallbackAction + Send + 'static,
    ) {
        self.interp.set_anim_callback(time, cb);
    }

    /// `RpHAnimHierarchySetAnimCallBack(hierarchy, NULL, …)`.
    pub fn clear_anim_callback(&mut self) {
        self.interp.clear_anim_callback();
    }

    /// `RpHAnimHierarchySetAnimLoopCallBack(hierarchy, cb, data)`: calls `cb` each time the
    /// animation loops (at most once per update).
    pub fn set_anim_loop_callback(
        &mut self,
        cb: impl FnMut(&mut HAnimInterpolator) -> CallbackAction + Send + 'static,
    ) {
        self.interp.set_anim_loop_callback(cb);
    }

    /// `RpHAnimHierarchySetAnimLoopCallBack(hierarchy, NULL, NULL)`.
    pub fn clear_anim_loop_callback(&mut self) {
        self.interp.clear_anim_loop_callback();
    }

    /// `RpHAnimHierarchyBlend(out, in1, in2, alpha)`: every node of this hierarchy's
    /// interpolated frames becomes the blend from `in1` (alpha 0) to `in2` (alpha 1)
    /// (`RtAnimInterpolatorBlend` with this hierarchy's blend callback). Inputs are other
    /// hierarchies' animations (`&HierarchyAnim`, `&HAnimInterpolator`) or this one
    /// ([`Operand::Out`]). Time does not advance; call [`HierarchyAnim::update_matrices`]
    /// afterwards.
    pub fn blend<'a>(
        &mut self,
        in1: impl Into<Operand<'a, HAnimInterpFrame>>,
        in2: impl Into<Operand<'a, HAnimInterpFrame>>,
        alpha: f32,
    ) -> Result<()> {
        self.interp.blend(in1, in2, alpha)
    }

    /// `RpHAnimHierarchyAddTogether(out, in1, in2)`: every node becomes `in1 + in2`
    /// (`RtAnimInterpolatorAddTogether`; delta animation: `in2` plays the delta).
    pub fn add_together<'a>(
        &mut self,
        in1: impl Into<Operand<'a, HAnimInterpFrame>>,
        in2: impl Into<Operand<'a, HAnimInterpFrame>>,
    ) -> Result<()> {
        self.interp.add_together(in1, in2)
    }

    /// `RpHAnimHierarchyBlendSubHierarchy(out, in1, in2, alpha)`: blends a sub-hierarchy's
    /// animation with one of its parent's topology (`RtAnimInterpolatorBlendSubInterpolator`,
    /// R-SUB-4).
    pub fn blend_sub_hierarchy<'a>(
        &mut self,
        in1: impl Into<Operand<'a, HAnimInterpFrame>>,
        in2: impl Into<Operand<'a, HAnimInterpFrame>>,
        alpha: f32,
    ) -> Result<()> {
        self.interp.blend_sub_interpolator(in1, in2, alpha)
    }

    /// `RpHAnimHierarchyAddSubHierarchy(out, main, sub)`: `main + sub` on the sub's nodes
    /// (`RtAnimInterpolatorAddSubInterpolator`).
    pub fn add_sub_hierarchy<'a>(
        &mut self,
        main: impl Into<Operand<'a, HAnimInterpFrame>>,
        sub: impl Into<Operand<'a, HAnimInterpFrame>>,
    ) -> Result<()> {
        self.interp.add_sub_interpolator(main, sub)
    }

    /// `RpHAnimHierarchyCopy(out, in)`: copies the interpolated frames of a hierarchy with
    /// the same node count (`RtAnimInterpolatorCopy`).
    pub fn copy_from(&mut self, other: &HierarchyAnim) -> Result<()> {
        self.interp.copy_frames_from(&other.interp)
    }

    fn check_nodes(&self, nodes: &[NodeInfo], what: &str) -> Result<()> {
        let f = self.job.node_flags();
        // Branch-free over the nodes (every update runs this).
        let differ = nodes
            .iter()
            .zip(f)
            .fold(0u32, |acc, (n, &f)| acc | (n.flags ^ f));
        if nodes.len() != f.len() || differ != 0 {
            return Err(Error::usage(format!(
                "{what}: the animation was made for another hierarchy ({} nodes, here {})",
                f.len(),
                nodes.len()
            )));
        }
        Ok(())
    }

    /// `RpHAnimHierarchyUpdateMatrices(hierarchy)` (legacy `RpHAnimUpdateHierarchyMatrices`):
    /// the hierarchy's matrix array and attached frames from the interpolated frames
    /// (R-HT-2…6), with the hierarchy's flags at the time of the call:
    ///
    /// * the initial parent matrix is the identity with
    ///   [`flags::LOCAL_SPACE_MATRICES`], else the LTM of the parent of `parentFrame`
    ///   (identity without one);
    /// * `M[i] = local[i] × M[parent]`, `local[i]` = `RpHAnimKeyFrameApply` of node `i`'s
    ///   frame ([`PoseJob`]);
    /// * [`flags::UPDATE_MODELLING_MATRICES`]: each attached frame's modelling matrix becomes
    ///   `local[i]`, and without UPDATELTMS the frame is marked dirty;
    /// * [`flags::UPDATE_LTMS`]: each attached frame's LTM becomes `M[i]` (in local space
    ///   `M[i] × LTM(parent of parentFrame)`, as RenderWare 3.7 does), and it is not
    ///   recomputed by the next synchronisation.
    ///
    /// Without a matrix array ([`flags::NO_MATRICES`]) only the frames are updated. Errors,
    /// before anything changes: a hierarchy of another topology than the one this animation
    /// was made for, a sub-hierarchy's animation (use
    /// [`HierarchyAnim::update_sub_matrices`]), NOMATRICES with LOCALSPACEMATRICES, an
    /// attached frame that does not exist.
    pub fn update_matrices(
        &mut self,
        hierarchy: &mut Hierarchy,
        frames: &mut Frames,
    ) -> Result<()> {
        const WHAT: &str = "RpHAnimHierarchyUpdateMatrices";
        if self.target != Target::Main {
            return Err(Error::usage(format!(
                "{WHAT}: a sub-hierarchy's animation updates through update_sub_matrices"
            )));
        }
        self.check_nodes(&hierarchy.nodes, WHAT)?;
        let hflags = hierarchy.flags;
        let parent = update::initial_parent(frames, hflags, hierarchy.parent_frame)?;
        let Hierarchy {
            nodes,
            matrices,
            parent_frame,
            ..
        } = hierarchy;
        run_update(
            &mut self.job,
            self.interp.frames(),
            hflags,
            nodes,
            matrices.as_deref_mut(),
            *parent_frame,
            frames,
            &parent,
        )
    }

    /// `RpHAnimHierarchyUpdateMatrices(subHierarchy)`: [`HierarchyAnim::update_matrices`]
    /// for a sub-hierarchy's animation, over the sub's nodes with the sub's flags, writing the
    /// parent's matrices of those nodes (the shared matrix array; call it after the parent's
    /// update, which it overwrites there). The initial parent matrix is the parent's matrix
    /// of the sub's root parent node when there is one, otherwise as for a hierarchy.
    pub fn update_sub_matrices(
        &mut self,
        sub: &SubHierarchy,
        parent: &mut Hierarchy,
        frames: &mut Frames,
    ) -> Result<()> {
        const WHAT: &str = "RpHAnimHierarchyUpdateMatrices";
        let start = match self.target {
            Target::Sub { start } if start == sub.start_node() => start,
            _ => {
                return Err(Error::usage(format!(
                    "{WHAT}: the animation was not made for this sub-hierarchy"
                )))
            }
        };
        let n = sub.num_nodes();
        self.check_nodes(sub.nodes(parent)?, WHAT)?;
        let sflags = sub.flags();
        let parent_frame = sub.parent_frame().or(parent.nodes[start].frame);
        let initial = match (sub.root_parent_offset(), parent.matrices.as_deref()) {
            (Some(k), Some(m)) => m.get(k).copied().unwrap_or(RwMatrix::IDENTITY),
            _ => update::initial_parent(frames, sflags, parent_frame)?,
        };
        let space_frame = parent.parent_frame;
        let range = start..start + n;
        let Hierarchy {
            nodes, matrices, ..
        } = parent;
        run_update(
            &mut self.job,
            self.interp.frames(),
            sflags,
            &nodes[range.clone()],
            matrices.as_deref_mut().map(|m| &mut m[range]),
            space_frame,
            frames,
            &initial,
        )
    }
}

/// The update of `RpHAnimHierarchyUpdateMatrices` on a hierarchy's (or a sub's share of its
/// parent's) nodes and matrices: checks, the pose job, then the frames (R-HT-4, R-HT-6).
#[allow(clippy::too_many_arguments)]
fn run_update(
    job: &mut PoseJob,
    interp_frames: &[HAnimInterpFrame],
    hflags: u32,
    nodes: &[NodeInfo],
    matrices: Option<&mut [RwMatrix]>,
    space_frame: Option<FrameId>,
    frames: &mut Frames,
    parent: &RwMatrix,
) -> Result<()> {
    let local_space = hflags & flags::LOCAL_SPACE_MATRICES != 0;
    if matrices.is_none() && local_space {
        return Err(Error::usage(
            "RpHAnimHierarchyUpdateMatrices: NOMATRICES with LOCALSPACEMATRICES",
        ));
    }
    let update_modelling = hflags & flags::UPDATE_MODELLING_MATRICES != 0;
    let update_ltms = hflags & flags::UPDATE_LTMS != 0;
    let touch_frames = update_modelling || update_ltms;
    if touch_frames {
        for node in nodes {
            if let Some(f) = node.frame {
                if frames.get(f).is_none() {
                    return Err(Error::usage(format!(
                        "RpHAnimHierarchyUpdateMatrices: node {} is attached to missing frame \
                         {}",
                        node.id, f.0
                    )));
                }
            }
        }
    }
    let hierarchy_ltm = if update_ltms && local_space {
        update::parent_ltm(frames, space_frame)?
    } else {
        RwMatrix::IDENTITY
    };
    if update_ltms {
        // Bring the frames' LTMs up to date first, so that dirty bits left from before cannot
        // recompute (and overwrite) the LTMs written below at the next sync.
        for node in nodes {
            if let Some(f) = node.frame {
                frames.get_ltm(f)?;
            }
        }
    }
    job.run(interp_frames, parent, matrices)?;
    if !touch_frames {
        return Ok(());
    }
    for (i, node) in nodes.iter().enumerate() {
        let Some(f) = node.frame else { continue };
        if update_modelling {
            if let Some(frame) = interp_frames.get(i) {
                *frames.matrix_mut(f)? = crate::stdkey::apply(frame);
            }
            if !update_ltms {
                frames.update_objects(f)?;
            }
        }
        if update_ltms {
            let Some(m) = job.world_matrix(i) else {
                continue;
            };
            let ltm = if local_space {
                RwMatrix::multiply(&m, &hierarchy_ltm)
            } else {
                m
            };
            frames.set_ltm(f, ltm)?;
            frames.mark_objects_dirty(f)?;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{Quat, Vec3};

    #[test]
    fn job_matches_rw_multiply_bit_for_bit() {
        let f = super::super::node_flags_from_parents(&[-1, 0, 1, 1, 0]).unwrap();
        let mut job = PoseJob::new(&f).unwrap();
        let frames: Vec<HAnimInterpFrame> = (0..5)
            .map(|i| HAnimInterpFrame {
                q: Quat::from_xyzw(0.1 * i as f32, 0.3, -0.2, 0.9).normalize(),
                t: Vec3::new(i as f32, 2.0, -1.5),
            })
            .collect();
        let parent = RwMatrix::translation(Vec3::new(3.0, 4.0, 5.0));
        let mut out = vec![RwMatrix::IDENTITY; 5];
        job.run_portable(&frames, &parent, Some(&mut out)).unwrap();
        let locals: Vec<RwMatrix> = frames.iter().map(crate::stdkey::apply).collect();
        let mut want = vec![RwMatrix::IDENTITY; 5];
        super::super::local_to_world(&f, &locals, &parent, &mut want).unwrap();
        for i in 0..5 {
            let (a, b) = (out[i], want[i]);
            assert_eq!(
                (a.right, a.up, a.at, a.pos),
                (b.right, b.up, b.at, b.pos),
                "{i}"
            );
        }
        assert_eq!(job.parent(3), Some(1));
        assert_eq!(job.parent(0), None);
        assert!(job.run(&frames[..4], &parent, None).is_err());
        assert!(PoseJob::new(&[1, 1]).is_err());
    }

    /// Whether every element of `a` is within 1e-6 of `b`'s scale: its largest element, or
    /// `extent` (the pose's largest translation element) if that is larger — a translation
    /// that is a sum of larger ones cancelling out is only as exact as those.
    fn close(a: &RwMatrix, b: &RwMatrix, extent: f32) -> bool {
        let rows = |m: &RwMatrix| [m.right, m.up, m.at, m.pos];
        let scale = rows(b)
            .iter()
            .map(|v| v.abs().max_element())
            .fold(extent, f32::max);
        rows(a)
            .iter()
            .zip(rows(b).iter())
            .all(|(x, y)| (*x - *y).abs().max_element() <= 1e-6 * scale)
    }

    /// The CPU-specific pass (fused multiply-adds where the CPU has AVX and FMA) against the
    /// portable one over random trees: every world matrix within 1e-6 of its largest
    /// element, and the same flags; the portable pass is `local_to_world` of
    /// `RpHAnimKeyFrameApply` bit for bit. A pass with one local element misplaced is not
    /// close.
    #[test]
    fn cpu_specific_pass_is_within_1e6_of_the_portable_pass_on_random_trees() {
        let mut seed = 0x9E37_79B9_7F4A_7C15u64;
        let mut rnd = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 40) as f32 / (1u64 << 24) as f32 * 2.0 - 1.0
        };
        for tree in 0..200 {
            let n = 1 + (tree * 7) % 70;
            // Depth-first: each node's parent is on the path to the previous node, mostly
            // the previous node itself (deep chains).
            let mut path = vec![0i32];
            let mut parents = vec![-1i32];
            for i in 1..n as i32 {
                let up = (rnd().abs() * 2.5) as usize;
                path.truncate(path.len().saturating_sub(up).max(1));
                parents.push(*path.last().unwrap());
                path.push(i);
            }
            let f = super::super::node_flags_from_parents(&parents).unwrap();
            let frames: Vec<HAnimInterpFrame> = (0..n)
                .map(|_| HAnimInterpFrame {
                    q: Quat::from_xyzw(rnd(), rnd(), rnd(), rnd() + 1.5).normalize(),
                    t: Vec3::new(rnd() * 10.0, rnd() * 10.0, rnd() * 10.0),
                })
                .collect();
            let parent = RwMatrix::translation(Vec3::new(rnd() * 100.0, rnd(), 3.0));
            let mut job = PoseJob::new(&f).unwrap();
            let (mut fast, mut portable) =
                (vec![RwMatrix::IDENTITY; n], vec![RwMatrix::IDENTITY; n]);
            job.run(&frames, &parent, Some(&mut fast)).unwrap();
            let fast_world = job.world().to_vec();
            job.run_portable(&frames, &parent, Some(&mut portable))
                .unwrap();
            let locals: Vec<RwMatrix> = frames.iter().map(crate::stdkey::apply).collect();
            let mut want = vec![RwMatrix::IDENTITY; n];
            super::super::local_to_world(&f, &locals, &parent, &mut want).unwrap();
            let extent = portable
                .iter()
                .chain([&parent])
                .map(|m| m.pos.abs().max_element())
                .fold(0.0f32, f32::max);
            for i in 0..n {
                let (a, b, c) = (fast[i], portable[i], want[i]);
                assert!(
                    close(&a, &b, extent),
                    "tree {tree} node {i}: {a:?} vs {b:?}"
                );
                let w = to_rw(&fast_world[i], a.flags);
                assert!(close(&w, &b, extent), "tree {tree} node {i}");
                assert_eq!(a.flags, b.flags);
                assert_eq!(
                    (b.right, b.up, b.at, b.pos),
                    (c.right, c.up, c.at, c.pos),
                    "tree {tree} node {i}"
                );
            }
        }
        // The test tells a misplaced element: swapping two elements of one row is far off.
        let mut m = RwMatrix::translation(Vec3::new(1.0, 2.0, 3.0));
        m.right = Vec3::new(0.6, 0.8, 0.0);
        let mut swapped = m;
        swapped.right = Vec3::new(0.8, 0.6, 0.0);
        assert!(close(&m, &m, 0.0) && !close(&swapped, &m, 0.0));
        let mut nudged = m;
        nudged.pos.z += 2.0 * 1e-6 * 3.0;
        assert!(!close(&nudged, &m, 0.0) && close(&nudged, &m, 10.0));
    }
}
