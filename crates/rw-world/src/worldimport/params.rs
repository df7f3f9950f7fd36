//! `RtWorldImportParameters` (§1.4): the union of the 3.1, 3.4 and 3.5+ fields with the
//! documented defaults (`RtWorldImportParametersInit`).

use rw_core::types::BBox;

use super::{ImportError, Result, MAX_TEX_COORDS};

/// `RpWorldFlag` bits of the world to build (`rpWORLD…`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WorldFlags(pub u32);

impl WorldFlags {
    /// `rpWORLDTRISTRIP`.
    pub const TRISTRIP: u32 = 0x01;
    /// `rpWORLDPOSITIONS` (never streamed, R-WI-FMT-1).
    pub const POSITIONS: u32 = 0x02;
    /// `rpWORLDTEXTURED`.
    pub const TEXTURED: u32 = 0x04;
    /// `rpWORLDPRELIT`.
    pub const PRELIT: u32 = 0x08;
    /// `rpWORLDNORMALS`.
    pub const NORMALS: u32 = 0x10;
    /// `rpWORLDLIGHT`.
    pub const LIGHT: u32 = 0x20;
    /// `rpWORLDMODULATEMATERIALCOLOR`.
    pub const MODULATE_MATERIAL_COLOR: u32 = 0x40;
    /// `rpWORLDTEXTURED2`.
    pub const TEXTURED2: u32 = 0x80;
    /// `rpWORLDSECTORSOVERLAP`: always set in the format word rwkit writes.
    pub const SECTORS_OVERLAP: u32 = 0x4000_0000;

    /// Whether every bit of `bits` is set.
    pub fn has(self, bits: u32) -> bool {
        self.0 & bits == bits
    }
}

/// `RwTextureAddressMode` of the legacy `mode` field.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AddressMode {
    /// `rwTEXTUREADDRESSWRAP`.
    Wrap,
    /// `rwTEXTUREADDRESSMIRROR`.
    Mirror,
    /// `rwTEXTUREADDRESSCLAMP`.
    Clamp,
    /// `rwTEXTUREADDRESSBORDER`.
    Border,
}

/// `RtWorldImportParameters`.
///
/// The legacy (3.1–3.4) welding fields (`weld_threshold`, `angular_threshold`, `uv_limit`,
/// `retain_creases`, `weld_polygons`, `mode`) map onto RtGCond parameters; they only act
/// when a geometry-conditioning pipeline runs, and this crate has none, so they are accepted
/// and have no effect (R-IMP-2: no pipeline, no conditioning).
#[derive(Debug, Clone, PartialEq)]
pub struct ImportParams {
    /// `worldSectorMaxSize`: the largest extent a sector's cell may have on any axis.
    pub world_sector_max_size: f32,
    /// `maxWorldSectorPolygons`: the most triangles a sector may hold (clamped to 65535).
    pub max_world_sector_polygons: i32,
    /// `maxOverlapPercent`: the overlap allowance, as a fraction (0.25 = 25 %).
    pub max_overlap_percent: f32,
    /// `calcNormals`: recompute the vertex normals.
    pub calc_normals: bool,
    /// `conditionGeometry`: run the geometry-conditioning pipeline, if one is set up.
    pub condition_geometry: bool,
    /// `userSpecifiedBBox` + `userBBox`: a minimum world box.
    pub user_bbox: Option<BBox>,
    /// `fixTJunctions`: fix the T-junctions the partitioning makes.
    pub fix_t_junctions: bool,
    /// `flags`: the RpWorldFlag bits of the world.
    pub flags: WorldFlags,
    /// `numTexCoordSets`: 0–8; 0 means "from the flags".
    pub num_tex_coord_sets: i32,
    /// `terminatorCheck`: the default terminator's criteria always apply.
    pub terminator_check: bool,
    /// `weldThreshold` (3.1–3.4).
    pub weld_threshold: f32,
    /// `angularThreshold` (3.1–3.4), a cosine.
    pub angular_threshold: f32,
    /// `uvLimit` (3.1–3.4).
    pub uv_limit: f32,
    /// `retainCreases` (3.1–3.4).
    pub retain_creases: bool,
    /// `weldPolygons` (3.1–3.4).
    pub weld_polygons: bool,
    /// `mode` (3.1–3.4).
    pub mode: AddressMode,
    /// `sortPolygons` (3.1–3.4): sort each sector's triangles by centroid.
    pub sort_polygons: bool,
    /// `cullZeroAreaPolygons` (3.1–3.4): drop zero-area triangles before the build.
    pub cull_zero_area_polygons: bool,
    /// `maxClosestCheck` (3.1; later the DEFAULT selector's data): candidates per axis.
    pub max_closest_check: i32,
    /// `spaceFillingSectors` (3.1): accepted and ignored (the kd-tree always fills space).
    pub space_filling_sectors: bool,
    /// `noAlphaInOverlap` (3.1): alpha polygons that straddle a plane are split.
    pub no_alpha_in_overlap: bool,
    /// `generateCollTrees` (3.1): build collision data per sector.
    pub generate_coll_trees: bool,
}

impl Default for ImportParams {
    /// `RtWorldImportParametersInit` (§1.4).
    fn default() -> Self {
        ImportParams {
            world_sector_max_size: f32::MAX,
            max_world_sector_polygons: 1024,
            max_overlap_percent: 0.25,
            calc_normals: true,
            condition_geometry: true,
            user_bbox: None,
            fix_t_junctions: true,
            flags: WorldFlags(
                WorldFlags::TEXTURED | WorldFlags::PRELIT | WorldFlags::NORMALS | WorldFlags::LIGHT,
            ),
            num_tex_coord_sets: 0,
            terminator_check: true,
            weld_threshold: 0.001,
            angular_threshold: 0.866_025_4,
            uv_limit: 16.0,
            retain_creases: false,
            weld_polygons: true,
            mode: AddressMode::Wrap,
            sort_polygons: false,
            cull_zero_area_polygons: false,
            max_closest_check: 20,
            space_filling_sectors: false,
            no_alpha_in_overlap: false,
            generate_coll_trees: false,
        }
    }
}

/// Parameters after R-WI-P-1 (checked, clamped, resolved).
#[derive(Debug, Clone)]
pub(crate) struct Resolved {
    pub p: ImportParams,
    pub max_polys: usize,
    pub sets: usize,
}

impl std::ops::Deref for Resolved {
    type Target = ImportParams;
    fn deref(&self) -> &ImportParams {
        &self.p
    }
}

impl ImportParams {
    /// `RtWorldImportParametersInit`.
    pub fn init() -> ImportParams {
        ImportParams::default()
    }

    /// The number of texture coordinate sets streamed (§1.4): `num_tex_coord_sets`, or from
    /// the flags when it is 0 (TEXTURED2 → 2, TEXTURED → 1, else 0).
    pub fn resolved_tex_coord_sets(&self) -> usize {
        if self.num_tex_coord_sets > 0 {
            return self.num_tex_coord_sets as usize;
        }
        if self.flags.has(WorldFlags::TEXTURED2) {
            2
        } else if self.flags.has(WorldFlags::TEXTURED) {
            1
        } else {
            0
        }
    }

    /// R-WI-FMT-1: the world format word.
    pub fn format_word(&self) -> u32 {
        (self.flags.0 & 0xFF & !WorldFlags::POSITIONS)
            | ((self.resolved_tex_coord_sets() as u32 & 0xFF) << 16)
            | WorldFlags::SECTORS_OVERLAP
    }

    /// The legacy `angularThreshold` (a cosine) as RtGCond's angle in degrees.
    pub fn angular_threshold_degrees(&self) -> f32 {
        self.angular_threshold.clamp(-1.0, 1.0).acos().to_degrees()
    }

    /// R-WI-P-1: rejects `max_world_sector_polygons ≤ 0`, `world_sector_max_size ≤ 0` (or
    /// NaN), `max_overlap_percent` outside 0–1 and `num_tex_coord_sets` outside 0–8; clamps
    /// the polygon limit to 65535.
    pub fn check(&self) -> Result<()> {
        self.validate().map(|_| ())
    }

    pub(crate) fn validate(&self) -> Result<Resolved> {
        let bad = |m: String| Err(ImportError::Parameter(m));
        if self.max_world_sector_polygons <= 0 {
            return bad(format!(
                "max_world_sector_polygons {} must be positive",
                self.max_world_sector_polygons
            ));
        }
        if self.world_sector_max_size.is_nan() || self.world_sector_max_size <= 0.0 {
            return bad(format!(
                "world_sector_max_size {} must be positive",
                self.world_sector_max_size
            ));
        }
        if !(0.0..=1.0).contains(&self.max_overlap_percent) {
            return bad(format!(
                "max_overlap_percent {} must be a fraction in 0..=1",
                self.max_overlap_percent
            ));
        }
        if !(0..=MAX_TEX_COORDS as i32).contains(&self.num_tex_coord_sets) {
            return bad(format!(
                "num_tex_coord_sets {} must be 0..=8",
                self.num_tex_coord_sets
            ));
        }
        if self.max_closest_check <= 0 {
            return bad(format!(
                "max_closest_check {} must be positive",
                self.max_closest_check
            ));
        }
        if let Some(b) = &self.user_bbox {
            if !b.inf.is_finite() || !b.sup.is_finite() || b.inf.cmpgt(b.sup).any() {
                return bad("user_bbox must be finite with inf ≤ sup".into());
            }
        }
        Ok(Resolved {
            p: self.clone(),
            max_polys: (self.max_world_sector_polygons as usize).min(super::MAX_SECTOR_ELEMENTS),
            sets: self.resolved_tex_coord_sets(),
        })
    }
}
