//! RpMaterial and material lists (User Guide Volume I, §13.4.5, §13.5.4): the material chunk
//! (0x07, L-11) and the material list (0x08, L-10) of geometries and worlds
//! (`RpMaterialStreamRead/Write`, `_rpMaterialListStreamRead/Write`).

use crate::engine::Engine;
use crate::error::{Error, Result, ResultExt};
use crate::plugin::Extension;
use crate::stream::ids::{EXTENSION, MATERIAL, MATLIST, STRUCT, TEXTURE};
use crate::stream::{ChunkRef, ContainerReader, LibraryId, Meta, ReadCtx, Writer};
use crate::texture::Texture;
use crate::types::{Rgba, SurfaceProperties};

/// `RpMaterial` (`RpMaterialCreate` = [`Material::new`], `RpMaterialClone` = `Clone`,
/// `RpMaterialDestroy` = `Drop`).
#[derive(Debug, Clone)]
pub struct Material {
    /// Stamps, unexpected children, struct tail.
    pub meta: Meta,
    /// Unused flags word (0 in real files), raw.
    pub flags: i32,
    /// `RpMaterialGetColor`, `RpMaterialSetColor`.
    pub color: Rgba,
    /// The word after the colour: garbage in RenderWare's files (P-4), raw.
    pub unused: u32,
    /// The stored "is textured" word; a Texture chunk follows iff non-zero.
    pub is_textured: i32,
    /// `RpMaterialGetSurfaceProperties`, `RpMaterialSetSurfaceProperties`; `None` in streams before 3.4 (R-VG-4), where the
    /// geometry's apply (see [`Material::effective_surface_properties`]).
    pub surface_props: Option<SurfaceProperties>,
    /// Surface properties inherited from a pre-3.4 geometry (not written back).
    pub inherited_surface_props: Option<SurfaceProperties>,
    /// `RpMaterialGetTexture`.
    pub texture: Option<Texture>,
    /// Plugin data.
    pub extension: Extension,
}

crate::impl_has_extension!(Material);

impl Material {
    /// `RpMaterialCreate`: white, surface properties (1, 1, 1), no texture.
    pub fn new(library_id: LibraryId) -> Self {
        Material {
            meta: Meta::new(library_id),
            flags: 0,
            color: Rgba::WHITE,
            unused: 0,
            is_textured: 0,
            surface_props: Some(SurfaceProperties::default()),
            inherited_surface_props: None,
            texture: None,
            extension: Extension::new(library_id),
        }
    }

    /// The surface properties lighting uses: the material's own, else the geometry's (pre-3.4
    /// streams, R-MA-4), else the default.
    pub fn effective_surface_properties(&self) -> SurfaceProperties {
        self.surface_props
            .or(self.inherited_surface_props)
            .unwrap_or_default()
    }

    /// `RpMaterialSetTexture`.
    pub fn set_texture(&mut self, texture: Option<Texture>) {
        self.texture = texture;
    }

    /// `RpMaterialStreamRead`.
    pub fn read(c: &ChunkRef<'_>, ctx: &mut ReadCtx<'_>) -> Result<Material> {
        let mut cr = ContainerReader::new(c);
        let s = cr.find_struct()?;
        let mut m = ctx.scope("struct", |ctx| {
            let mut r = s.reader();
            let flags = r.i32()?;
            let color = r.rgba()?;
            let unused = r.u32()?;
            let is_textured = r.i32()?;
            // Two legal sizes (P-17): 16 bytes before 3.4, 28 with surface properties.
            let surface_props = if r.remaining() >= 12 {
                Some(r.surface_props()?)
            } else {
                None
            };
            let struct_tail = ctx.struct_tail(&mut r);
            Ok(Material {
                meta: Meta::read(c, &s, struct_tail),
                flags,
                color,
                unused,
                is_textured,
                surface_props,
                inherited_surface_props: None,
                texture: None,
                extension: Extension::default(),
            })
        })?;
        if m.is_textured != 0 {
            let t = cr.find(TEXTURE, "texture")?;
            m.texture = Some(ctx.scope("texture", |ctx| Texture::read(&t, ctx))?);
        }
        let ext = cr.find(EXTENSION, "extension")?;
        let engine = ctx.engine;
        ctx.scope("extension", |ctx| {
            engine.material.read_extension(&ext, &mut m, ctx)
        })?;
        m.meta.layout = cr.finish(ctx)?;
        Ok(m)
    }

    /// `RpMaterialStreamWrite`.
    pub fn write(&self, engine: &Engine, w: &mut Writer) -> Result<()> {
        let mut c = w.container(MATERIAL, self.meta.library_id, &self.meta.layout);
        c.child(w);
        let m = w.begin(STRUCT, self.meta.struct_id);
        w.i32(self.flags);
        w.rgba(self.color);
        w.u32(self.unused);
        let is_textured = match (&self.texture, self.is_textured) {
            (None, _) => 0,
            (Some(_), 0) => 1,
            (Some(_), v) => v,
        };
        w.i32(is_textured);
        if let Some(sp) = &self.surface_props {
            w.surface_props(sp);
        }
        w.bytes(&self.meta.struct_tail);
        w.end(m);
        if let Some(t) = &self.texture {
            c.child(w);
            t.write(engine, w)?;
        }
        c.child(w);
        engine.material.write_extension(self, w)?;
        c.finish(w);
        Ok(())
    }
}

/// A material list: distinct materials in chunk order and the slots that refer to them
/// (R-MA-3). Slot `i` of a geometry or world is `materials[slots[i]]`.
#[derive(Debug, Clone)]
pub struct MaterialList {
    /// Stamps, unexpected children, struct tail.
    pub meta: Meta,
    /// Distinct materials, in the order their chunks appear.
    pub materials: Vec<Material>,
    /// For each slot, the index into `materials`.
    pub slots: Vec<usize>,
}

impl MaterialList {
    /// An empty list.
    pub fn new(library_id: LibraryId) -> Self {
        MaterialList {
            meta: Meta::new(library_id),
            materials: Vec::new(),
            slots: Vec::new(),
        }
    }

    /// `RpGeometryGetNumMaterials`: the number of slots.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// Whether there are no slots.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// `RpGeometryGetMaterial`: the material of slot `i`.
    pub fn get(&self, i: usize) -> Option<&Material> {
        self.materials.get(*self.slots.get(i)?)
    }

    /// The material of slot `i`, mutable (shared by every slot that refers to it).
    pub fn get_mut(&mut self, i: usize) -> Option<&mut Material> {
        let m = *self.slots.get(i)?;
        self.materials.get_mut(m)
    }

    /// Appends a slot with a new material.
    pub fn push(&mut self, m: Material) {
        self.materials.push(m);
        self.slots.push(self.materials.len() - 1);
    }

    /// Appends a slot that shares the material of slot `i` (`RpMaterialAddRef`).
    pub fn push_instance(&mut self, i: usize) -> Result<()> {
        let m = *self
            .slots
            .get(i)
            .ok_or_else(|| Error::usage(format!("no material slot {i}")))?;
        self.slots.push(m);
        Ok(())
    }

    /// How many slots refer to material `m` (its reference count from this list).
    pub fn ref_count(&self, m: usize) -> usize {
        self.slots.iter().filter(|&&s| s == m).count()
    }

    /// `RpGeometryForAllMaterials`: materials in slot order.
    pub fn iter(&self) -> impl Iterator<Item = &Material> {
        self.slots.iter().filter_map(|&m| self.materials.get(m))
    }

    /// `_rpMaterialListStreamRead`: slot `-1` takes the next Material chunk, `j ≥ 0` reuses
    /// slot `j < i` (R-MA-3).
    pub fn read(c: &ChunkRef<'_>, ctx: &mut ReadCtx<'_>) -> Result<MaterialList> {
        let mut cr = ContainerReader::new(c);
        let s = cr.find_struct()?;
        let (encoding, struct_tail) = ctx.scope("struct", |ctx| {
            let mut r = s.reader();
            let n = r.i32()?;
            let n = r.check_count("material slots", i64::from(n), 4)?;
            let mut enc = Vec::with_capacity(n);
            for _ in 0..n {
                enc.push(r.i32()?);
            }
            Ok((enc, ctx.struct_tail(&mut r)))
        })?;
        let mut list = MaterialList {
            meta: Meta::read(c, &s, struct_tail),
            materials: Vec::new(),
            slots: Vec::with_capacity(encoding.len()),
        };
        for (i, &e) in encoding.iter().enumerate() {
            if e < 0 {
                let mc = cr
                    .find(MATERIAL, "material")
                    .within_with(|| format!("[{i}]"))?;
                let m = ctx.scope(format!("material[{i}]"), |ctx| Material::read(&mc, ctx))?;
                list.push(m);
            } else {
                let j = e as usize;
                if j >= i {
                    return Err(Error::invalid(
                        s.payload_offset + 4 + 4 * i as u64,
                        format!("material slot {i} refers to slot {j}, which is not before it"),
                    ));
                }
                list.slots.push(list.slots[j]);
            }
        }
        list.meta.layout = cr.finish(ctx)?;
        Ok(list)
    }

    /// `_rpMaterialListStreamWrite`: `-1` for a material's first slot, the first slot's index
    /// for later ones.
    pub fn write(&self, engine: &Engine, w: &mut Writer) -> Result<()> {
        let mut c = w.container(MATLIST, self.meta.library_id, &self.meta.layout);
        c.child(w);
        let m = w.begin(STRUCT, self.meta.struct_id);
        w.i32(self.slots.len() as i32);
        let mut first_slot = vec![None; self.materials.len()];
        let mut order = Vec::new();
        for (i, &s) in self.slots.iter().enumerate() {
            match first_slot.get(s).copied().flatten() {
                Some(j) => w.i32(j as i32),
                None => {
                    if s >= first_slot.len() {
                        return Err(Error::usage(format!(
                            "material slot {i} refers to material {s}, which does not exist"
                        )));
                    }
                    first_slot[s] = Some(i);
                    order.push(s);
                    w.i32(-1);
                }
            }
        }
        w.bytes(&self.meta.struct_tail);
        w.end(m);
        for s in order {
            c.child(w);
            self.materials[s].write(engine, w)?;
        }
        c.finish(w);
        Ok(())
    }
}
