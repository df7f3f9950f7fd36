//! Partition schemes (§2.8): terminators, selectors, iterators and evaluators
//! (`RtWorldImportSetBuildCallBacks`, `RtWorldImportSetStandardBuildPartitionSelector`), and
//! guide trees (`RtWorldImportGuideKDTree`, §2.8 "Guided build").

use rw_core::types::BBox;

/// A plane axis; the stream codes it as the byte offset 0, 4 or 8.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Axis {
    /// x (type 0).
    X,
    /// y (type 4).
    Y,
    /// z (type 8).
    Z,
}

impl Axis {
    /// All three, in tie-break order.
    pub const ALL: [Axis; 3] = [Axis::X, Axis::Y, Axis::Z];

    /// The coordinate index 0, 1, 2.
    pub fn index(self) -> usize {
        self as usize
    }

    /// The plane `type` word: 0, 4, 8.
    pub fn plane_type(self) -> i32 {
        4 * self as i32
    }

    /// The axis of a plane `type` word.
    pub fn from_plane_type(t: i32) -> Option<Axis> {
        match t {
            0 => Some(Axis::X),
            4 => Some(Axis::Y),
            8 => Some(Axis::Z),
            _ => None,
        }
    }

    /// The axis of coordinate index 0, 1, 2.
    pub fn from_index(i: usize) -> Axis {
        [Axis::X, Axis::Y, Axis::Z][i.min(2)]
    }
}

/// `RtWorldImportPartition` without its statistics: a candidate plane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Partition {
    /// `type`.
    pub axis: Axis,
    /// `value`.
    pub value: f32,
}

/// `RtWorldImportBuildClipStatistics`: what a candidate does to the sector's polygons.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ClipStatistics {
    /// `numPotentialSplit`: polygons with vertices strictly on both sides (no overlap).
    pub num_potential_split: usize,
    /// `numPotentialLeft`.
    pub num_potential_left: usize,
    /// `numPotentialRight`.
    pub num_potential_right: usize,
    /// `numActualSplit`: polygons that must be clipped under the overlap limits.
    pub num_actual_split: usize,
    /// `numActualLeft`: polygons on the left, split ones included.
    pub num_actual_left: usize,
    /// `numActualRight`: polygons on the right, split ones included.
    pub num_actual_right: usize,
    /// `numMaterialLeft`: distinct materials on the left.
    pub num_material_left: usize,
    /// `numMaterialRight`.
    pub num_material_right: usize,
    /// `numMaterialSplits`: materials present on both sides.
    pub num_material_splits: usize,
    /// `numMaterialSector`: distinct materials in the sector.
    pub num_material_sector: usize,
    /// `overlapLeft`: (leftValue − value) / (box sup − value).
    pub overlap_left: f64,
    /// `overlapRight`: (value − rightValue) / (value − box inf).
    pub overlap_right: f64,
}

/// `RtWorldImportBuildSector` as callbacks see it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BuildSectorInfo {
    /// `boundingBox`: the build box.
    pub bbox: BBox,
    /// The box of the sector's vertices (`None` when it has no polygons).
    pub tight: Option<BBox>,
    /// `numPolygons`.
    pub num_polygons: usize,
    /// Distinct vertices used (counted exactly only when it could exceed 65535; otherwise
    /// an upper bound of 3 × polygons).
    pub num_vertices: usize,
}

impl BuildSectorInfo {
    /// The build box's extent on `a`.
    pub fn extent(&self, a: Axis) -> f64 {
        f64::from(self.bbox.sup[a.index()]) - f64::from(self.bbox.inf[a.index()])
    }
}

/// `RtWorldImportBuildStatus`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BuildStatus {
    /// `depth`: the root is 0.
    pub depth: usize,
}

/// `RtWorldImportPartitionTerminator`: true to stop partitioning the sector.
pub trait Terminator: Send + Sync {
    /// The decision.
    fn terminate(&self, sector: &BuildSectorInfo, status: &BuildStatus) -> bool;
}

/// `RtWorldImportPartitionIterator`: the candidates of a selector.
pub trait PartitionIterator: Send + Sync {
    /// The candidates, in order (earlier wins ties).
    fn candidates(&self, sector: &BuildSectorInfo, status: &BuildStatus) -> Vec<Partition>;
}

/// `RtWorldImportPartitionEvaluator`: a score, lower is better.
pub trait Evaluator: Send + Sync {
    /// The score of `partition`, whose statistics are `stats`.
    fn evaluate(
        &self,
        sector: &BuildSectorInfo,
        partition: &Partition,
        stats: &ClipStatistics,
    ) -> f64;
}

/// `RtWorldImportDefaultPartitionTerminator`'s criteria are applied by the builder itself
/// (R-WI-T-1); this terminator never stops on its own (`RtWorldImportNeverPartitionTerminator`).
pub struct NeverTerminator;

impl Terminator for NeverTerminator {
    fn terminate(&self, _: &BuildSectorInfo, _: &BuildStatus) -> bool {
        false
    }
}

/// A terminator that always stops (for tests of R-WI-T-2).
pub struct AlwaysTerminator;

impl Terminator for AlwaysTerminator {
    fn terminate(&self, _: &BuildSectorInfo, _: &BuildStatus) -> bool {
        true
    }
}

/// `RtWorldImportMaximumLegalPartitionTerminator`: stop once the sector fits 16-bit indices.
pub struct MaximumLegalTerminator;

impl Terminator for MaximumLegalTerminator {
    fn terminate(&self, s: &BuildSectorInfo, _: &BuildStatus) -> bool {
        s.num_vertices <= super::MAX_SECTOR_ELEMENTS && s.num_polygons <= super::MAX_SECTOR_ELEMENTS
    }
}

/// `RtWorldImportDepthPartitionTerminator`: stop at depth ≥ the given depth.
pub struct DepthTerminator(pub usize);

impl Terminator for DepthTerminator {
    fn terminate(&self, _: &BuildSectorInfo, st: &BuildStatus) -> bool {
        st.depth >= self.0
    }
}

/// `RtWorldImportSizePartitionTerminator` (the white paper's size terminator): stop iff every
/// extent of the build box is below the size.
pub struct SizeTerminator(pub f32);

impl Terminator for SizeTerminator {
    fn terminate(&self, s: &BuildSectorInfo, _: &BuildStatus) -> bool {
        Axis::ALL.iter().all(|&a| s.extent(a) < f64::from(self.0))
    }
}

/// `RtWorldImportSectorAspectSizePartitionTerminator`: stop when each extent ≤ its limit.
pub struct SectorAspectSizeTerminator(pub [f32; 3]);

impl Terminator for SectorAspectSizeTerminator {
    fn terminate(&self, s: &BuildSectorInfo, _: &BuildStatus) -> bool {
        Axis::ALL
            .iter()
            .all(|&a| s.extent(a) <= f64::from(self.0[a.index()]))
    }
}

/// The white paper's regular iterator (`RtWorldImportRegularIntervalPartitionIterator` on
/// one axis): `samples` candidates at `inf + k·(sup − inf)/samples`, k = 0..samples−1, of the
/// build box.
pub struct RegularIterator {
    /// The axis.
    pub axis: Axis,
    /// The number of samples.
    pub samples: u32,
}

impl RegularIterator {
    /// The k-th value on a box, computed as the white paper does (f32).
    pub fn value(inf: f32, sup: f32, k: u32, samples: u32) -> f32 {
        inf + (k as f32) * (sup - inf) / samples as f32
    }
}

impl PartitionIterator for RegularIterator {
    fn candidates(&self, s: &BuildSectorInfo, _: &BuildStatus) -> Vec<Partition> {
        let a = self.axis.index();
        (0..self.samples)
            .map(|k| Partition {
                axis: self.axis,
                value: RegularIterator::value(s.bbox.inf[a], s.bbox.sup[a], k, self.samples),
            })
            .collect()
    }
}

/// `RtWorldImportMiddleAxisPartitionIterator` `[inferred]`: the midpoint of each axis of the
/// build box.
pub struct MiddleAxisIterator;

impl PartitionIterator for MiddleAxisIterator {
    fn candidates(&self, s: &BuildSectorInfo, _: &BuildStatus) -> Vec<Partition> {
        Axis::ALL
            .iter()
            .map(|&a| Partition {
                axis: a,
                value: ((f64::from(s.bbox.inf[a.index()]) + f64::from(s.bbox.sup[a.index()])) / 2.0)
                    as f32,
            })
            .collect()
    }
}

/// `RtWorldImportBalancedPartitionEvaluator` (the white paper's formula):
/// `(max(L, R)/(L + R) − 0.5) × 2` on the actual left and right counts; 0 is best.
pub struct BalancedEvaluator;

/// The balance formula of [`BalancedEvaluator`].
pub fn balance(left: usize, right: usize) -> f64 {
    let (l, r) = (left as f64, right as f64);
    if l + r == 0.0 {
        return 1.0;
    }
    (l.max(r) / (l + r) - 0.5) * 2.0
}

impl Evaluator for BalancedEvaluator {
    fn evaluate(&self, _: &BuildSectorInfo, _: &Partition, st: &ClipStatistics) -> f64 {
        balance(st.num_actual_left, st.num_actual_right)
    }
}

/// `RtWorldImportPotentialSplitPartitionEvaluator`: potential splits / polygons.
pub struct PotentialSplitEvaluator;

impl Evaluator for PotentialSplitEvaluator {
    fn evaluate(&self, s: &BuildSectorInfo, _: &Partition, st: &ClipStatistics) -> f64 {
        st.num_potential_split as f64 / s.num_polygons.max(1) as f64
    }
}

/// `RtWorldImportExtentPartitionEvaluator`: −(extent of the build box on the axis).
pub struct ExtentEvaluator;

impl Evaluator for ExtentEvaluator {
    fn evaluate(&self, s: &BuildSectorInfo, p: &Partition, _: &ClipStatistics) -> f64 {
        -s.extent(p.axis)
    }
}

/// `RtWorldImportMaterialCutsPartitionEvaluator`: materials on both sides.
pub struct MaterialCutsEvaluator;

impl Evaluator for MaterialCutsEvaluator {
    fn evaluate(&self, _: &BuildSectorInfo, _: &Partition, st: &ClipStatistics) -> f64 {
        st.num_material_splits as f64
    }
}

/// `RtWorldImportFuzzyBalancedPartitionEvaluator` (rwkit's formula): balance + potential
/// splits / N + 0.5 · material cuts / materials.
pub struct FuzzyBalancedEvaluator;

impl Evaluator for FuzzyBalancedEvaluator {
    fn evaluate(&self, s: &BuildSectorInfo, _: &Partition, st: &ClipStatistics) -> f64 {
        balance(st.num_actual_left, st.num_actual_right)
            + st.num_potential_split as f64 / s.num_polygons.max(1) as f64
            + 0.5 * st.num_material_splits as f64 / st.num_material_sector.max(1) as f64
    }
}

/// How a custom scheme selects partitions.
pub enum Selector {
    /// rwkit's `RwDefault` selection (empty-space cuts, then snapped candidates).
    RwDefault,
    /// The longest tight axis at the median vertex coordinate.
    Median,
    /// The white paper's selector: every candidate of the iterator scored by the evaluator;
    /// the lowest wins (ties: the earlier candidate).
    Evaluate {
        /// The candidates.
        iterator: Box<dyn PartitionIterator>,
        /// The score.
        evaluator: Box<dyn Evaluator>,
    },
}

/// `RtWorldImportSetBuildCallBacks(selector, terminator)`.
pub struct CustomScheme {
    /// The partition selector.
    pub selector: Selector,
    /// The partition terminator (combined with the default criteria when
    /// `terminator_check` is set, R-WI-T-2).
    pub terminator: Box<dyn Terminator>,
}

/// A node of a guide tree (`RtWorldImportGuideKDTree`).
#[derive(Debug, Clone, PartialEq)]
pub struct GuideNode {
    /// The partition, or `None` for a leaf.
    pub partition: Option<Partition>,
    /// The left (less) child.
    pub left: Option<Box<GuideNode>>,
    /// The right (more) child.
    pub right: Option<Box<GuideNode>>,
}

impl GuideNode {
    /// A leaf.
    pub fn leaf() -> GuideNode {
        GuideNode {
            partition: None,
            left: None,
            right: None,
        }
    }

    /// `RtWorldImportGuideKDAddPartition`: subdivides this leaf (a non-leaf is
    /// re-partitioned and loses its children).
    pub fn add_partition(&mut self, axis: Axis, value: f32) -> &mut GuideNode {
        self.partition = Some(Partition { axis, value });
        self.left = Some(Box::new(GuideNode::leaf()));
        self.right = Some(Box::new(GuideNode::leaf()));
        self
    }

    /// `RtWorldImportGuideKDDeletePartition`: removes the children.
    pub fn delete_partition(&mut self) {
        *self = GuideNode::leaf();
    }

    /// The left child (after [`GuideNode::add_partition`]).
    pub fn left_mut(&mut self) -> Option<&mut GuideNode> {
        self.left.as_deref_mut()
    }

    /// The right child.
    pub fn right_mut(&mut self) -> Option<&mut GuideNode> {
        self.right.as_deref_mut()
    }
}

/// `RtWorldImportGuideKDTree`: a user-made kd-tree the GUIDED selector follows (R-WI-G-1).
#[derive(Debug, Clone, PartialEq)]
pub struct GuideKdTree {
    /// `bbox`.
    pub bbox: BBox,
    /// The root node.
    pub root: GuideNode,
}

impl GuideKdTree {
    /// `RtWorldImportGuideKDCreate`.
    pub fn new(bbox: BBox) -> GuideKdTree {
        GuideKdTree {
            bbox,
            root: GuideNode::leaf(),
        }
    }
}

/// The partition scheme of a build.
#[derive(Default)]
pub enum Scheme {
    /// rwkit's emulation of RW's default scheme (§2.8 "`Scheme::RwDefault`").
    #[default]
    RwDefault,
    /// The longest axis of the tight box at the median vertex coordinate (fast previews).
    Median,
    /// rwkit's surface-area-heuristic scheme (§6), a format-compatible modern builder.
    Sah,
    /// `rwBUILDPARTITIONSELECTOR_GUIDED`: follow a guide tree (R-WI-G-1).
    Guided(GuideKdTree),
    /// `RtWorldImportSetBuildCallBacks`: a custom selector and terminator.
    Custom(CustomScheme),
}

impl Scheme {
    /// The scheme named `name` on the command line (`rwdefault`, `median`, `sah`).
    pub fn from_name(name: &str) -> Option<Scheme> {
        match name.to_ascii_lowercase().as_str() {
            "rwdefault" | "default" | "rw" => Some(Scheme::RwDefault),
            "median" => Some(Scheme::Median),
            "sah" => Some(Scheme::Sah),
            _ => None,
        }
    }
}
