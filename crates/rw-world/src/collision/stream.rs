//! The collision plugin stream (chunk 0x11D on RpGeometry and RpWorldSector; spec ch27-29
//! §4.2–4.3) and `RpCollisionPluginAttach`.
//!
//! Current layout (library ≥ 0x36001), written back byte for byte:
//!
//! ```text
//! u32 engineVersion (≥ 0x36001)
//! chunk COLLTREE (0x2C) { chunk STRUCT (0x01) {
//!     u32 flags; f32 inf[3]; f32 sup[3]; u32 numEntries; u32 numSplits;
//!     numSplits × { u8 type, u8 contents, u16 index, f32 value } × 2 (left, right);
//!     if flags & USEMAP: u16 map[numEntries] } }
//! ```
//!
//! Legacy layout (first word < 0x36001: the leaf count), read and converted; it is written
//! in the current layout.

use std::sync::Arc;

use rw_core::error::{Error, Result};
use rw_core::geometry::Geometry;
use rw_core::plugin::registry::downcast;
use rw_core::plugin::{PluginData, StreamCodec};
use rw_core::stream::{LibraryId, ReadCtx, Reader, Writer};
use rw_core::types::{BBox, V3d};
use rw_core::world::WorldSector;
use rw_core::Engine;

use super::tree::{
    self, CollSector, CollSplit, CollTree, CONTENTS_MAXCOUNT, CONTENTS_SPLIT, USEMAP,
};
use super::{geometry_triangles, sector_triangles, COLLISION_PLUGIN_ID};

/// `rwID_COLLTREE`.
pub const COLLTREE_CHUNK: u32 = 0x2C;
/// `rwID_STRUCT`.
const STRUCT_CHUNK: u32 = 0x01;
/// The first library version that writes the COLLTREE layout.
pub const FIRST_COLLTREE_VERSION: u32 = 0x36001;
/// The engine version rwkit writes for trees it builds or converts (3.7.0.2).
pub const WRITE_VERSION: u32 = 0x37002;

/// `RpCollisionData`: the collision tree of one world sector or geometry, with what is
/// needed to write it back as read.
#[derive(Debug, Clone, PartialEq)]
pub struct CollisionData {
    /// The tree.
    pub tree: CollTree,
    /// The stored engine version word.
    pub engine_version: u32,
    /// Stamp of the COLLTREE chunk.
    pub colltree_stamp: LibraryId,
    /// Stamp of its STRUCT chunk.
    pub struct_stamp: LibraryId,
    /// Read from the legacy layout (written in the current one).
    pub legacy: bool,
}

impl CollisionData {
    /// Wraps a freshly built tree, stamped `stamp`.
    pub fn new(tree: CollTree, stamp: LibraryId) -> CollisionData {
        CollisionData {
            tree,
            engine_version: WRITE_VERSION,
            colltree_stamp: stamp,
            struct_stamp: stamp,
            legacy: false,
        }
    }
}

/// What the codec needs from the owner: its triangles and, for legacy trees, the box.
trait Owner {
    fn triangles(&self) -> Option<(Vec<V3d>, Vec<[u16; 3]>)>;
    fn triangle_count(&self) -> usize;
    fn legacy_bbox(&self) -> BBox;
}

impl Owner for Geometry {
    fn triangles(&self) -> Option<(Vec<V3d>, Vec<[u16; 3]>)> {
        let (v, t) = geometry_triangles(self)?;
        Some((v.to_vec(), t))
    }
    fn triangle_count(&self) -> usize {
        self.triangles.len()
    }
    fn legacy_bbox(&self) -> BBox {
        let s = self
            .morph_targets
            .first()
            .map(|m| m.bounding_sphere)
            .unwrap_or_default();
        let r = V3d::splat(s.radius);
        BBox {
            sup: s.center + r,
            inf: s.center - r,
        }
    }
}

impl Owner for WorldSector {
    fn triangles(&self) -> Option<(Vec<V3d>, Vec<[u16; 3]>)> {
        Some((self.vertices.clone(), sector_triangles(self)))
    }
    fn triangle_count(&self) -> usize {
        self.triangle_count()
    }
    fn legacy_bbox(&self) -> BBox {
        self.tight_bbox().unwrap_or_else(|| self.bbox())
    }
}

fn read_current(r: &mut Reader<'_>, version: u32) -> Result<CollisionData> {
    let ct = r.chunk()?;
    if ct.type_id != COLLTREE_CHUNK {
        return Err(r.invalid(format!(
            "chunk 0x{:X} where COLLTREE (0x2C) was expected",
            ct.type_id
        )));
    }
    let mut cr = ct.reader();
    let st = cr.chunk()?;
    if st.type_id != STRUCT_CHUNK || !cr.is_empty() {
        return Err(cr.invalid("COLLTREE must hold exactly one STRUCT"));
    }
    let mut s = st.reader();
    let flags = s.u32()?;
    let inf = s.v3d()?;
    let sup = s.v3d()?;
    let num_entries = s.u32()?;
    let num_splits = s.u32()?;
    if num_entries > u32::from(u16::MAX) || num_splits > u32::from(u16::MAX) {
        return Err(s.invalid(format!(
            "{num_entries} entries, {num_splits} splits (at most 65535)"
        )));
    }
    let ns = s.check_count("collision splits", i64::from(num_splits), 16)?;
    let mut splits = Vec::with_capacity(ns);
    for _ in 0..ns {
        let mut side = || -> Result<CollSector> {
            Ok(CollSector {
                kind: s.u8()?,
                contents: s.u8()?,
                index: s.u16()?,
                value: s.f32()?,
            })
        };
        let left = side()?;
        let right = side()?;
        splits.push(CollSplit { left, right });
    }
    let map = if flags & USEMAP != 0 {
        let n = s.check_count("collision map", i64::from(num_entries), 2)?;
        let mut m = Vec::with_capacity(n);
        for _ in 0..n {
            m.push(s.u16()?);
        }
        Some(m)
    } else {
        None
    };
    if !s.is_empty() {
        return Err(s.invalid(format!("{} bytes after the collision tree", s.remaining())));
    }
    Ok(CollisionData {
        tree: CollTree {
            flags,
            bbox: BBox { sup, inf },
            num_entries: num_entries as u16,
            splits,
            map,
        },
        engine_version: version,
        colltree_stamp: ct.library_id,
        struct_stamp: st.library_id,
        legacy: false,
    })
}

/// Legacy node kind of a split node.
const LEGACY_SPLIT: u32 = 2;

fn read_legacy<O: Owner>(
    r: &mut Reader<'_>,
    num_leaves: u32,
    owner: &O,
    ctx: &mut ReadCtx<'_>,
) -> Result<CollisionData> {
    let at = r.offset();
    let num_triangles = r.u32()?;
    if num_leaves == 0 || num_leaves > 0x1_0000 || num_triangles > u32::from(u16::MAX) {
        return Err(r.invalid(format!(
            "legacy tree of {num_leaves} leaves, {num_triangles} triangles"
        )));
    }
    let num_splits = (num_leaves - 1) as usize;
    r.check_count("legacy splits", num_splits as i64, 16)?;
    let mut raw = Vec::with_capacity(num_splits);
    for _ in 0..num_splits {
        raw.push((r.u32()?, r.u32()?, r.f32()?, r.f32()?));
    }
    let nl = if num_splits == 0 {
        1
    } else {
        num_leaves as usize
    };
    r.check_count("legacy leaves", nl as i64, 4)?;
    let mut leaves = Vec::with_capacity(nl);
    for _ in 0..nl {
        let w = r.u32()?;
        leaves.push(((w & 0xFFFF) as u16, (w >> 16) as u16));
    }
    let n = r.check_count("legacy map", i64::from(num_triangles), 4)?;
    let mut map = Vec::with_capacity(n);
    for _ in 0..n {
        let e = r.i32()?;
        map.push(u16::try_from(e).map_err(|_| r.invalid(format!("legacy map entry {e}")))?);
    }
    let mut splits = Vec::with_capacity(num_splits);
    let mut too_big = false;
    for (types, indices, lv, rv) in raw {
        let axis = ((types >> 16) & 0xFF) as u8;
        if ![0, 4, 8].contains(&axis) {
            return Err(Error::invalid(at, format!("legacy split axis {axis}")));
        }
        let mut side = |kind: u32, index: u16, value: f32, neg: bool| -> Result<CollSector> {
            let (contents, index) = if kind == LEGACY_SPLIT {
                (CONTENTS_SPLIT, index)
            } else {
                let &(first, count) = leaves.get(usize::from(index)).ok_or_else(|| {
                    Error::invalid(at, format!("legacy leaf {index} out of range"))
                })?;
                if count > u16::from(CONTENTS_MAXCOUNT) {
                    too_big = true;
                }
                (count.min(u16::from(CONTENTS_MAXCOUNT)) as u8, first)
            };
            Ok(CollSector {
                kind: axis | if neg { tree::TYPE_NEG } else { 0 },
                contents,
                index,
                value,
            })
        };
        let left = side((types >> 8) & 0xFF, (indices >> 16) as u16, lv, true)?;
        let right = side(types & 0xFF, (indices & 0xFFFF) as u16, rv, false)?;
        splits.push(CollSplit { left, right });
    }
    let mut tree = CollTree {
        flags: USEMAP,
        bbox: owner.legacy_bbox(),
        num_entries: num_triangles as u16,
        splits,
        map: Some(map),
    };
    if too_big {
        ctx.diag(
            at,
            "legacy collision leaf over 239 triangles: tree rebuilt from the triangles",
        );
        let (v, t) = owner
            .triangles()
            .ok_or_else(|| Error::invalid(at, "cannot rebuild the legacy collision tree"))?;
        tree = tree::build(&v, &t)
            .ok_or_else(|| Error::invalid(at, "cannot rebuild the legacy collision tree"))?;
    }
    Ok(CollisionData {
        tree,
        engine_version: WRITE_VERSION,
        colltree_stamp: LibraryId::DEFAULT,
        struct_stamp: LibraryId::DEFAULT,
        legacy: true,
    })
}

fn read_any<O: Owner>(
    r: &mut Reader<'_>,
    owner: &O,
    ctx: &mut ReadCtx<'_>,
) -> Result<Box<dyn PluginData>> {
    let first = r.u32()?;
    let data = if first >= FIRST_COLLTREE_VERSION {
        read_current(r, first)?
    } else {
        read_legacy(r, first, owner, ctx)?
    };
    let n = owner.triangle_count();
    if usize::from(data.tree.num_entries) != n {
        return Err(r.invalid(format!(
            "collision tree of {} entries for {n} triangles",
            data.tree.num_entries
        )));
    }
    data.tree
        .validate()
        .map_err(|m| r.invalid(format!("invalid collision tree: {m}")))?;
    Ok(Box::new(data))
}

fn write_data(d: &CollisionData, w: &mut Writer) {
    let t = &d.tree;
    w.u32(d.engine_version.max(FIRST_COLLTREE_VERSION));
    let ct = w.begin(COLLTREE_CHUNK, d.colltree_stamp);
    let st = w.begin(STRUCT_CHUNK, d.struct_stamp);
    w.u32(t.flags);
    w.v3d(t.bbox.inf);
    w.v3d(t.bbox.sup);
    w.u32(u32::from(t.num_entries));
    w.u32(t.splits.len() as u32);
    for s in &t.splits {
        for c in [&s.left, &s.right] {
            w.u8(c.kind);
            w.u8(c.contents);
            w.u16(c.index);
            w.f32(c.value);
        }
    }
    if t.flags & USEMAP != 0 {
        let n = usize::from(t.num_entries);
        for i in 0..n {
            w.u16(
                t.map
                    .as_ref()
                    .and_then(|m| m.get(i).copied())
                    .unwrap_or(i as u16),
            );
        }
    }
    w.end(st);
    w.end(ct);
}

/// The geometry stream callbacks of RpCollision (`_rpCollisionGeometryRead/Write/Size`).
/// Invalid data is an error, so the chunk stays raw (and the geometry has no tree).
pub struct GeometryCollisionCodec;

impl StreamCodec<Geometry> for GeometryCollisionCodec {
    fn read(
        &self,
        r: &mut Reader<'_>,
        owner: &Geometry,
        ctx: &mut ReadCtx<'_>,
    ) -> Result<Box<dyn PluginData>> {
        read_any(r, owner, ctx)
    }
    fn write(&self, data: &dyn PluginData, _owner: &Geometry, w: &mut Writer) -> Result<bool> {
        write_data(downcast::<CollisionData>(data)?, w);
        Ok(true)
    }
}

/// The world-sector stream callbacks of RpCollision (`_rpCollisionWorldSectorRead/…`).
pub struct SectorCollisionCodec;

impl StreamCodec<WorldSector> for SectorCollisionCodec {
    fn read(
        &self,
        r: &mut Reader<'_>,
        owner: &WorldSector,
        ctx: &mut ReadCtx<'_>,
    ) -> Result<Box<dyn PluginData>> {
        read_any(r, owner, ctx)
    }
    fn write(&self, data: &dyn PluginData, _owner: &WorldSector, w: &mut Writer) -> Result<bool> {
        write_data(downcast::<CollisionData>(data)?, w);
        Ok(true)
    }
}

/// `RpCollisionPluginAttach`: registers the geometry and world-sector collision extensions
/// (0x11D) with their stream codecs. Before `Engine::start`; attaching twice is an error.
pub fn attach(engine: &mut Engine) -> Result<()> {
    let e = engine.plugins_mut()?;
    if e.geometry.is_registered(COLLISION_PLUGIN_ID)
        || e.world_sector.is_registered(COLLISION_PLUGIN_ID)
    {
        return Err(Error::usage("RpCollisionPluginAttach: already attached"));
    }
    e.geometry.register(COLLISION_PLUGIN_ID)?;
    e.geometry
        .register_stream(COLLISION_PLUGIN_ID, Arc::new(GeometryCollisionCodec))?;
    e.world_sector.register(COLLISION_PLUGIN_ID)?;
    e.world_sector
        .register_stream(COLLISION_PLUGIN_ID, Arc::new(SectorCollisionCodec))?;
    Ok(())
}
