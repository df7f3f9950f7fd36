//! What one frame draws (spec rendering §5): a camera, render states, the current world's
//! lights, an optional world (BSP with sectors) and atomics in API order; built from rw-core
//! clumps and worlds. [`Scene::draw_list`] yields RenderWare's draw order (Exact) or
//! rw-render's opaque-then-sorted order (Sorted).

use std::collections::HashMap;
use std::sync::Arc;

use glam::{Vec2, Vec3};
use rw_core::clump::Clump;
use rw_core::frame::FrameId;
use rw_core::frustum::FrustumTest;
use rw_core::geometry::{flags, Geometry};
use rw_core::material::MaterialList;
use rw_core::mesh::MeshHeader;
use rw_core::texture::Texture;
use rw_core::texture_read::{LoadedTexture, TextureReader};
use rw_core::types::{BBox, Rgba, RwMatrix, Sphere};
use rw_core::world::{Sector, World};

use crate::camera::RenderCamera;
use crate::light::SceneLight;
use crate::material::{mesh_blends, DrawMaterial, MAX_LIGHTS};
use crate::state::{ColourOrder, LightingModel, OrderMode, RenderState, WorldRenderOrder};
use crate::texture::{RenderTexture, SamplerKey};

/// `rpATOMICRENDER`.
pub const ATOMIC_RENDER: u32 = 0x04;

/// One mesh (`RpMesh`): a material and a triangle list (strips already expanded).
#[derive(Debug, Clone, PartialEq)]
pub struct DrawMesh {
    /// Slot in the owner's material list.
    pub material: usize,
    /// Triangle-list indices.
    pub indices: Vec<u32>,
    /// Lowest and highest vertex index used (the mesh's instanced vertex range, §3.5).
    pub vertex_range: (u32, u32),
}

/// Vertex data of an atomic's geometry or a world sector, in the owner's space.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DrawGeometry {
    /// `rpGEOMETRY…` / `rpWORLD…` flags.
    pub flags: u32,
    /// Positions.
    pub positions: Vec<Vec3>,
    /// Normals (with `rpGEOMETRYNORMALS`).
    pub normals: Option<Vec<Vec3>>,
    /// Prelight colours (with `rpGEOMETRYPRELIT`).
    pub prelit: Option<Vec<Rgba>>,
    /// The first UV set.
    pub uvs: Option<Vec<Vec2>>,
    /// The second UV set (`rpGEOMETRYTEXTURED2` with two sets), for the MatFX dual pass.
    pub uvs2: Option<Vec<Vec2>>,
    /// Meshes in mesh-header order.
    pub meshes: Vec<DrawMesh>,
}

impl DrawGeometry {
    /// Whether the mesh has vertex alpha: a prelight alpha ≠ 255 in its vertex range (§3.5).
    pub fn vertex_alpha(&self, mesh: &DrawMesh) -> bool {
        let Some(p) = &self.prelit else {
            return false;
        };
        let (lo, hi) = mesh.vertex_range;
        p.get(lo as usize..=(hi as usize).min(p.len().saturating_sub(1)))
            .is_some_and(|s| s.iter().any(|c| c.a != 255))
    }

    /// Whether a texture is applied (§3.4): TEXTURED or TEXTURED2 and a UV set.
    pub fn can_texture(&self) -> bool {
        self.flags & (flags::TEXTURED | flags::TEXTURED2) != 0 && self.uvs.is_some()
    }

    /// Builds meshes from `(triangle, material)` pairs: one mesh per material in first-use
    /// order. Triangles with an index out of range or a non-finite vertex are dropped with a
    /// warning.
    pub fn set_triangles(
        &mut self,
        triangles: impl IntoIterator<Item = ([u32; 3], usize)>,
        warnings: &mut Vec<String>,
        what: &str,
    ) {
        let n = self.positions.len() as u32;
        let mut meshes: Vec<DrawMesh> = Vec::new();
        let mut slot: HashMap<usize, usize> = HashMap::new();
        let (mut bad_index, mut bad_value) = (0usize, 0usize);
        for (t, m) in triangles {
            if t.iter().any(|&i| i >= n) {
                bad_index += 1;
                continue;
            }
            if t.iter().any(|&i| !self.positions[i as usize].is_finite()) {
                bad_value += 1;
                continue;
            }
            let k = *slot.entry(m).or_insert_with(|| {
                meshes.push(DrawMesh {
                    material: m,
                    indices: Vec::new(),
                    vertex_range: (u32::MAX, 0),
                });
                meshes.len() - 1
            });
            let mesh = &mut meshes[k];
            mesh.indices.extend_from_slice(&t);
            for i in t {
                mesh.vertex_range.0 = mesh.vertex_range.0.min(i);
                mesh.vertex_range.1 = mesh.vertex_range.1.max(i);
            }
        }
        if bad_index > 0 {
            warnings.push(format!(
                "{what}: {bad_index} triangles index past the {n} vertices; not drawn"
            ));
        }
        if bad_value > 0 {
            warnings.push(format!(
                "{what}: {bad_value} triangles have non-finite (NaN/inf) vertices; not drawn"
            ));
        }
        self.meshes = meshes;
    }
}

/// The triangles of a mesh header in mesh order (strips expanded with RW's alternating
/// winding, degenerate triangles dropped).
pub fn mesh_header_triangles(h: &MeshHeader) -> Vec<([u32; 3], usize)> {
    let mut out = Vec::new();
    for m in &h.meshes {
        let mat = usize::try_from(m.material).unwrap_or(usize::MAX);
        let s = &m.indices;
        if h.is_tristrip() {
            for i in 0..s.len().saturating_sub(2) {
                let t = if i % 2 == 0 {
                    [s[i], s[i + 1], s[i + 2]]
                } else {
                    [s[i + 1], s[i], s[i + 2]]
                };
                if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] {
                    out.push((t, mat));
                }
            }
        } else {
            for t in s.chunks_exact(3) {
                out.push(([t[0], t[1], t[2]], mat));
            }
        }
    }
    out
}

impl DrawGeometry {
    /// The first morph target of an `RpGeometry` (or `positions`/`normals` given instead, e.g.
    /// skinned ones), its prelight, first UV set and meshes (from the BinMesh header, else the
    /// triangles grouped by material).
    pub fn from_geometry(
        g: &Geometry,
        skinned: Option<(&[Vec3], &[Vec3])>,
        warnings: &mut Vec<String>,
        what: &str,
    ) -> DrawGeometry {
        let mut d = DrawGeometry {
            flags: g.format,
            ..Default::default()
        };
        if g.is_native() {
            warnings.push(format!(
                "{what}: native (pre-instanced) geometry holds no platform-neutral data; not drawn"
            ));
            return d;
        }
        let Some(t) = g.morph_targets.first() else {
            warnings.push(format!("{what}: no morph target; not drawn"));
            return d;
        };
        let (pos, nrm) = match skinned {
            Some((p, n)) => (p, n),
            None => (&t.vertices[..], &t.normals[..]),
        };
        d.positions = pos.to_vec();
        let n = d.positions.len();
        if g.format & flags::NORMALS != 0 && nrm.len() == n {
            d.normals = Some(nrm.to_vec());
        }
        if let Some(p) = &g.prelit {
            if g.format & flags::PRELIT != 0 && p.len() == n {
                d.prelit = Some(p.clone());
            }
        }
        if let Some(uv) = g.tex_coords.first() {
            if uv.len() == n {
                d.uvs = Some(uv.iter().map(|c| Vec2::new(c.u, c.v)).collect());
            }
        }
        if let Some(uv) = g.tex_coords.get(1) {
            if uv.len() == n && d.uvs.is_some() {
                d.uvs2 = Some(uv.iter().map(|c| Vec2::new(c.u, c.v)).collect());
            }
        }
        let tris: Vec<([u32; 3], usize)> = match g.mesh_header() {
            Some(h) if !h.meshes.is_empty() => mesh_header_triangles(h),
            _ => {
                let mut v: Vec<([u32; 3], usize)> = g
                    .triangles
                    .iter()
                    .map(|t| (t.vertices.map(u32::from), usize::from(t.material)))
                    .collect();
                v.sort_by_key(|t| t.1);
                v
            }
        };
        d.set_triangles(tris, warnings, what);
        d
    }
}

/// An atomic to draw (`RpAtomic`): its geometry, materials, frame LTM and flags.
#[derive(Debug, Clone)]
pub struct DrawAtomic {
    /// A label for traces and warnings.
    pub name: String,
    /// Vertex data in object space.
    pub geometry: DrawGeometry,
    /// The geometry's materials.
    pub materials: Vec<DrawMaterial>,
    /// The atomic frame's LTM.
    pub ltm: RwMatrix,
    /// `RpAtomicGetFlags`: only atomics with `rpATOMICRENDER` (4) are drawn.
    pub flags: u32,
    /// Whether the atomic was added to the world (`RpWorldAddClump`): it then gets local
    /// lights and sector ties.
    pub in_world: bool,
    /// `RpMatFXAtomicQueryEffects`: the atomic's MatFX materials draw their effects.
    pub matfx: bool,
}

impl DrawAtomic {
    /// `RpAtomicGetWorldBoundingSphere`: the sphere of the transformed vertices' box centre
    /// (the geometry's own sphere is not trusted for skinned vertices).
    pub fn world_bounding_sphere(&self) -> Sphere {
        let ok = |p: &&Vec3| p.is_finite();
        let mut it = self.geometry.positions.iter().filter(ok);
        let Some(first) = it.next() else {
            return Sphere::default();
        };
        let first = self.ltm.transform_point(*first);
        let (mut inf, mut sup) = (first, first);
        for &p in it {
            let q = self.ltm.transform_point(p);
            inf = inf.min(q);
            sup = sup.max(q);
        }
        let center = (inf + sup) * 0.5;
        let r2 = self
            .geometry
            .positions
            .iter()
            .filter(ok)
            .map(|&p| (self.ltm.transform_point(p) - center).length_squared())
            .fold(0.0f32, f32::max);
        Sphere {
            center,
            radius: r2.sqrt(),
        }
    }
}

/// A sphere around points: the centre of their box and the largest distance from it.
pub fn bounding_sphere(points: &[Vec3]) -> Sphere {
    let Some(b) = BBox::calculate(points) else {
        return Sphere::default();
    };
    let center = (b.inf + b.sup) * 0.5;
    let radius = points
        .iter()
        .map(|p| (*p - center).length())
        .fold(0.0f32, f32::max);
    Sphere { center, radius }
}

/// A world sector to draw (`RpWorldSector`), in world space.
#[derive(Debug, Clone)]
pub struct DrawSector {
    /// Vertex data (world space).
    pub geometry: DrawGeometry,
    /// The sector's box.
    pub bbox: BBox,
    /// The sector render callback's answer: `false` draws neither the sector nor its atomics
    /// (as a callback returning NULL, §5.1).
    pub enabled: bool,
    /// `RpMatFXWorldSectorQueryEffects`: the sector's MatFX materials draw their effects.
    pub matfx: bool,
}

/// The BSP tree of a world (`RpPlaneSector` / `RpWorldSector`), sectors by index.
#[derive(Debug, Clone)]
pub enum Bsp {
    /// A split on an axis.
    Plane {
        /// 0 x, 1 y, 2 z.
        axis: usize,
        /// The plane's position.
        value: f32,
        /// Largest coordinate of the left (low) subtree.
        left_value: f32,
        /// Smallest coordinate of the right (high) subtree.
        right_value: f32,
        /// Low side.
        left: Box<Bsp>,
        /// High side.
        right: Box<Bsp>,
    },
    /// A world sector.
    Leaf(usize),
}

impl Bsp {
    /// The sectors whose BSP region overlaps the box `inf..sup` (the tie walk of §2.5:
    /// descend left when `inf[axis] < leftValue`, right when `sup[axis] > rightValue`).
    pub fn sectors_overlapping(&self, inf: Vec3, sup: Vec3) -> Vec<usize> {
        let mut out = Vec::new();
        let mut stack = vec![self];
        while let Some(n) = stack.pop() {
            match n {
                Bsp::Leaf(i) => out.push(*i),
                Bsp::Plane {
                    axis,
                    left_value,
                    right_value,
                    left,
                    right,
                    ..
                } => {
                    if sup[*axis] > *right_value {
                        stack.push(right);
                    }
                    if inf[*axis] < *left_value {
                        stack.push(left);
                    }
                }
            }
        }
        out
    }
}

/// A world to draw (`RpWorld`): flags, materials, sectors and the BSP.
#[derive(Debug, Clone)]
pub struct DrawWorld {
    /// `RpWorldGetFlags` (same bits as the geometry flags).
    pub flags: u32,
    /// `RpWorldGetMaterial`.
    pub materials: Vec<DrawMaterial>,
    /// Sectors in stream order.
    pub sectors: Vec<DrawSector>,
    /// The tree.
    pub bsp: Bsp,
    /// `RpWorldGetRenderOrder`.
    pub render_order: WorldRenderOrder,
}

/// Resolves material textures (`RwTextureRead` through a TXD and the image path) and keeps
/// one upload form per loaded texture.
#[derive(Debug, Default)]
pub struct TextureSource {
    /// The reader: current dictionary and image path.
    pub reader: TextureReader,
    cache: HashMap<usize, (Arc<LoadedTexture>, Option<Arc<RenderTexture>>)>,
}

impl TextureSource {
    /// A source reading the `;`-separated image path `path`, with an empty dictionary.
    pub fn with_path(path: &str) -> TextureSource {
        TextureSource {
            reader: TextureReader::with_path(path),
            cache: HashMap::new(),
        }
    }

    /// A material texture's raster ready for upload; `None` (with a warning) when the name
    /// is found in neither the dictionary nor the image path, or its raster cannot be used.
    pub fn resolve(
        &mut self,
        t: &Texture,
        warnings: &mut Vec<String>,
    ) -> Option<Arc<RenderTexture>> {
        let name = t.name.text();
        let Some(loaded) = self.reader.resolve(t) else {
            warnings.push(format!(
                "texture '{name}' not found in the dictionary or image path; drawn untextured"
            ));
            return None;
        };
        self.upload(&loaded, warnings)
    }

    /// `RwTextureRead` of a texture chunk without a warning when it is not found.
    pub fn resolve_loaded(&mut self, t: &Texture) -> Option<Arc<LoadedTexture>> {
        self.reader.resolve(t)
    }

    /// The upload form of a loaded texture (one per texture); `None` (with a warning) when
    /// its raster cannot be used.
    pub fn upload(
        &mut self,
        loaded: &Arc<LoadedTexture>,
        warnings: &mut Vec<String>,
    ) -> Option<Arc<RenderTexture>> {
        let name = &loaded.name;
        let loaded = Arc::clone(loaded);
        let key = Arc::as_ptr(&loaded) as usize;
        if let Some((_, r)) = self.cache.get(&key) {
            return r.clone();
        }
        let r = match RenderTexture::from_loaded(&loaded) {
            Ok(r) => Some(Arc::new(r)),
            Err(e) => {
                warnings.push(format!("texture '{name}': {e}; drawn untextured"));
                None
            }
        };
        self.cache.insert(key, (loaded, r.clone()));
        r
    }

    /// The materials of a material list with their textures resolved (MatFX frames, which
    /// need a frame hierarchy, left to the camera).
    pub fn materials(
        &mut self,
        list: &MaterialList,
        warnings: &mut Vec<String>,
    ) -> Vec<DrawMaterial> {
        self.materials_with_frames(list, warnings, &|_| None)
    }

    /// The materials of a material list with their textures and RpMatFX data resolved;
    /// `frame_ltm` gives a MatFX frame's LTM and whether a directional or spot light hangs
    /// from it.
    pub fn materials_with_frames(
        &mut self,
        list: &MaterialList,
        warnings: &mut Vec<String>,
        frame_ltm: &dyn Fn(FrameId) -> Option<(RwMatrix, bool)>,
    ) -> Vec<DrawMaterial> {
        let mut out = Vec::with_capacity(list.len());
        for i in 0..list.len() {
            let Some(m) = list.get(i) else { continue };
            let mut d = DrawMaterial {
                color: m.color,
                surface: m.effective_surface_properties(),
                ..Default::default()
            };
            if let Some(t) = &m.texture {
                d.sampler = SamplerKey::from_filter_addressing(t.filter_addressing);
                d.texture = self.resolve(t, warnings);
            }
            if let Some(fx) = rw_fx::matfx::material_data(m) {
                if fx.effects != rw_fx::matfx::Effects::Null {
                    d.fx = Some(Arc::new(crate::matfx::from_material(
                        self, m, fx, frame_ltm, warnings,
                    )));
                }
            }
            out.push(d);
        }
        out
    }
}

/// Which object a draw comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Source {
    /// `Scene::atomics[i]`.
    Atomic(usize),
    /// `DrawWorld::sectors[i]`.
    Sector(usize),
}

/// One mesh draw of a frame, in order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DrawUnit {
    /// The owner.
    pub source: Source,
    /// The mesh index within the owner.
    pub mesh: usize,
    /// Whether blending is on (§3.5).
    pub blended: bool,
}

/// Everything one frame draws (`RwCameraBeginUpdate` … `RwCameraEndUpdate`).
#[derive(Debug, Clone)]
pub struct Scene {
    /// The camera.
    pub camera: RenderCamera,
    /// Render states.
    pub state: RenderState,
    /// The current world's lights in the order they were added (`RpWorldAddLight`).
    pub lights: Vec<SceneLight>,
    /// Whether the camera is in a world (without one there is no dynamic lighting, §2.5).
    pub world_current: bool,
    /// The world's static geometry.
    pub world: Option<DrawWorld>,
    /// Atomics in API order (`RpClumpRender` order for clumps: reverse stream order).
    pub atomics: Vec<DrawAtomic>,
    /// Exact or Sorted.
    pub order: OrderMode,
    /// Point/spot light equations.
    pub lighting: LightingModel,
    /// Material colour before or after clamping.
    pub colour_order: ColourOrder,
    /// Most non-ambient lights per draw (≤ 8).
    pub max_lights: usize,
    /// Sorted mode: Z write for blended meshes (on, as RW).
    pub blended_zwrite: bool,
    /// Warnings met while building the scene (missing textures, bad triangles, …).
    pub warnings: Vec<String>,
}

impl Scene {
    /// An empty scene in a current world without lights, PC render states, Sorted order.
    pub fn new(camera: RenderCamera) -> Scene {
        Scene {
            camera,
            state: RenderState::default(),
            lights: Vec::new(),
            world_current: true,
            world: None,
            atomics: Vec::new(),
            order: OrderMode::Sorted,
            lighting: LightingModel::Reference,
            colour_order: ColourOrder::Pc,
            max_lights: MAX_LIGHTS,
            blended_zwrite: true,
            warnings: Vec::new(),
        }
    }

    /// Adds a clump's atomics as `RpClumpRender` walks them: reverse stream order (RW inserts
    /// atomics at the list head, §5.2), frames synchronised. `skinned[i]`, when given, replaces
    /// atomic `i`'s positions and normals.
    pub fn add_clump_with(
        &mut self,
        clump: &mut Clump,
        textures: &mut TextureSource,
        in_world: bool,
        skinned: &[Option<(&[Vec3], &[Vec3])>],
    ) {
        clump.sync_dirty();
        let ltms: Vec<Option<RwMatrix>> = (0..clump.frames.len())
            .map(|f| clump.frames.get_ltm(FrameId(f as u32)).ok())
            .collect();
        for i in (0..clump.atomics.len()).rev() {
            let what = format!("atomic {i}");
            let Some(g) = clump.atomic_geometry(i) else {
                self.warnings
                    .push(format!("{what}: no geometry; not drawn"));
                continue;
            };
            let sk = skinned.get(i).copied().flatten();
            let geometry = DrawGeometry::from_geometry(g, sk, &mut self.warnings, &what);
            let frame_ltm = |f: FrameId| -> Option<(RwMatrix, bool)> {
                let m = *ltms.get(f.0 as usize)?.as_ref()?;
                let directional = clump.lights.iter().any(|l| {
                    u32::try_from(l.frame).ok() == Some(f.0)
                        && matches!(l.object.light_type, 1 | 0x81 | 0x82)
                });
                Some((m, directional))
            };
            let materials =
                textures.materials_with_frames(&g.materials, &mut self.warnings, &frame_ltm);
            let atomic = &clump.atomics[i];
            let flags = atomic.flags;
            let ltm = match u32::try_from(atomic.frame) {
                Ok(f) => clump.frames.get_ltm(FrameId(f)).unwrap_or_else(|e| {
                    self.warnings
                        .push(format!("{what}: frame {f}: {e}; drawn at the origin"));
                    RwMatrix::IDENTITY
                }),
                Err(_) => RwMatrix::IDENTITY,
            };
            self.atomics.push(DrawAtomic {
                name: what,
                geometry,
                materials,
                ltm,
                flags,
                in_world,
                matfx: rw_fx::matfx::atomic_query_effects(atomic),
            });
        }
    }

    /// [`add_clump_with`](Self::add_clump_with) without skinned vertices.
    pub fn add_clump(&mut self, clump: &mut Clump, textures: &mut TextureSource, in_world: bool) {
        self.add_clump_with(clump, textures, in_world, &[]);
    }

    /// Sets the world to draw: every sector's vertices, prelight, normals (unpacked), first
    /// UV set and meshes; the world's materials with their textures.
    pub fn set_world(&mut self, world: &World, textures: &mut TextureSource) {
        let materials = textures.materials(&world.materials, &mut self.warnings);
        let mut sectors = Vec::new();
        let bsp = build_bsp(&world.root, &mut sectors, world, &mut self.warnings);
        self.world = Some(DrawWorld {
            flags: world.format,
            materials,
            sectors,
            bsp,
            render_order: WorldRenderOrder::BackToFront,
        });
    }

    /// The bounding sphere of everything drawn (sectors' vertices and atomics' spheres).
    pub fn bounding_sphere(&self) -> Sphere {
        let mut pts: Vec<Vec3> = Vec::new();
        if let Some(w) = &self.world {
            for s in &w.sectors {
                pts.extend(s.geometry.positions.iter().filter(|p| p.is_finite()));
            }
        }
        for a in &self.atomics {
            if a.flags & ATOMIC_RENDER != 0 {
                pts.extend(
                    a.geometry
                        .positions
                        .iter()
                        .filter(|p| p.is_finite())
                        .map(|&p| a.ltm.transform_point(p)),
                );
            }
        }
        bounding_sphere(&pts)
    }

    /// The sectors `RpWorldRender` visits, in order (§5.1): the BSP walked with the camera
    /// frustum's box, both-sided planes ordered by the world's render order, leaves kept when
    /// their box passes the frustum-plane test.
    pub fn sector_order(&self) -> Vec<usize> {
        let Some(w) = &self.world else {
            return Vec::new();
        };
        let fb = self.camera.frustum_bbox();
        let cam = self.camera.orthonormal_ltm().0.pos;
        let mut out = Vec::new();
        let mut stack = vec![&w.bsp];
        while let Some(n) = stack.pop() {
            match n {
                Bsp::Leaf(i) => {
                    if w.sectors
                        .get(*i)
                        .is_some_and(|s| self.camera.box_visible(&s.bbox))
                    {
                        out.push(*i);
                    }
                }
                Bsp::Plane {
                    axis,
                    value,
                    left_value,
                    right_value,
                    left,
                    right,
                } => {
                    let l = fb.inf[*axis] < *left_value;
                    let r = *right_value < fb.sup[*axis];
                    match (l, r) {
                        (true, true) => {
                            let higher = cam[*axis] > *value;
                            let left_first = match w.render_order {
                                WorldRenderOrder::BackToFront => higher,
                                WorldRenderOrder::FrontToBack => !higher,
                            };
                            // Stack: push the second child first.
                            if left_first {
                                stack.push(right);
                                stack.push(left);
                            } else {
                                stack.push(left);
                                stack.push(right);
                            }
                        }
                        (true, false) => stack.push(left),
                        (false, true) => stack.push(right),
                        (false, false) => {}
                    }
                }
            }
        }
        out
    }

    /// The objects drawn this frame in RenderWare's order (§5.1, §5.2): for each visible
    /// sector, the sector then its tied atomics (reverse order of being added, each atomic
    /// once, sphere test ≠ OUTSIDE, only with `rpATOMICRENDER`); then the atomics not in the
    /// world (or all atomics without a world) in API order, without a frustum test.
    pub fn object_order(&self) -> Vec<Source> {
        let mut out = Vec::new();
        let mut rendered = vec![false; self.atomics.len()];
        if let Some(w) = &self.world {
            let mut ties: Vec<Vec<usize>> = vec![Vec::new(); w.sectors.len()];
            for (i, a) in self.atomics.iter().enumerate().rev() {
                if !a.in_world {
                    continue;
                }
                let s = a.world_bounding_sphere();
                let r = Vec3::splat(s.radius);
                for k in w.bsp.sectors_overlapping(s.center - r, s.center + r) {
                    if let Some(t) = ties.get_mut(k) {
                        t.push(i);
                    }
                }
            }
            for k in self.sector_order() {
                if !w.sectors[k].enabled {
                    continue;
                }
                out.push(Source::Sector(k));
                for &i in &ties[k] {
                    if rendered[i] {
                        continue;
                    }
                    rendered[i] = true;
                    let a = &self.atomics[i];
                    if a.flags & ATOMIC_RENDER != 0
                        && self.camera.test_sphere(&a.world_bounding_sphere())
                            != FrustumTest::Outside
                    {
                        out.push(Source::Atomic(i));
                    }
                }
            }
        }
        for (i, a) in self.atomics.iter().enumerate() {
            let by_world = self.world.is_some() && a.in_world;
            if !by_world && a.flags & ATOMIC_RENDER != 0 {
                out.push(Source::Atomic(i));
            }
        }
        out
    }

    /// The geometry and materials of a source.
    pub fn source(&self, s: Source) -> Option<(&DrawGeometry, &[DrawMaterial])> {
        match s {
            Source::Atomic(i) => self.atomics.get(i).map(|a| (&a.geometry, &a.materials[..])),
            Source::Sector(i) => {
                let w = self.world.as_ref()?;
                w.sectors.get(i).map(|x| (&x.geometry, &w.materials[..]))
            }
        }
    }

    /// Whether a source draws its materials' MatFX effects (`RpMatFXAtomicQueryEffects`,
    /// `RpMatFXWorldSectorQueryEffects`).
    pub fn matfx_enabled(&self, s: Source) -> bool {
        match s {
            Source::Atomic(i) => self.atomics.get(i).is_some_and(|a| a.matfx),
            Source::Sector(i) => self
                .world
                .as_ref()
                .and_then(|w| w.sectors.get(i))
                .is_some_and(|x| x.matfx),
        }
    }

    /// Whether mesh `m` of a source blends (§3.5).
    pub fn mesh_blended(&self, s: Source, m: usize) -> bool {
        let Some((g, mats)) = self.source(s) else {
            return false;
        };
        let Some(mesh) = g.meshes.get(m) else {
            return false;
        };
        let default = DrawMaterial::default();
        let mat = mats.get(mesh.material).unwrap_or(&default);
        mesh_blends(g.vertex_alpha(mesh), mat, g.can_texture())
    }

    /// The sort key of a source in Sorted mode: distance from the camera to the atomic's
    /// world bounding-sphere centre or the sector box centre.
    fn distance(&self, s: Source) -> f32 {
        let cam = self.camera.orthonormal_ltm().0.pos;
        let c = match s {
            Source::Atomic(i) => self.atomics[i].world_bounding_sphere().center,
            Source::Sector(i) => {
                let b = self
                    .world
                    .as_ref()
                    .map(|w| w.sectors[i].bbox)
                    .unwrap_or_default();
                (b.inf + b.sup) * 0.5
            }
        };
        (c - cam).length()
    }

    /// The mesh draws of the frame in order (§5.3). Exact: [`object_order`](Self::object_order)
    /// with each object's meshes in mesh order. Sorted: opaque meshes first in Exact order,
    /// then blended ones back to front by object distance (ties in Exact order), an object's
    /// blended meshes together in mesh order.
    pub fn draw_list(&self) -> Vec<DrawUnit> {
        let mut exact = Vec::new();
        for s in self.object_order() {
            let n = self.source(s).map_or(0, |(g, _)| g.meshes.len());
            for m in 0..n {
                exact.push(DrawUnit {
                    source: s,
                    mesh: m,
                    blended: self.mesh_blended(s, m),
                });
            }
        }
        if self.order == OrderMode::Exact {
            return exact;
        }
        let mut out: Vec<DrawUnit> = exact.iter().copied().filter(|u| !u.blended).collect();
        let mut groups: Vec<(f32, Vec<DrawUnit>)> = Vec::new();
        let mut index: HashMap<Source, usize> = HashMap::new();
        for u in exact.iter().filter(|u| u.blended) {
            let k = *index.entry(u.source).or_insert_with(|| {
                groups.push((self.distance(u.source), Vec::new()));
                groups.len() - 1
            });
            groups[k].1.push(*u);
        }
        groups.sort_by(|a, b| b.0.total_cmp(&a.0));
        for (_, g) in groups {
            out.extend(g);
        }
        out
    }
}

fn build_bsp(
    s: &Sector,
    sectors: &mut Vec<DrawSector>,
    world: &World,
    warnings: &mut Vec<String>,
) -> Bsp {
    match s {
        Sector::Plane(p) => Bsp::Plane {
            axis: match p.plane_type {
                4 => 1,
                8 => 2,
                _ => 0,
            },
            value: p.value,
            left_value: p.left_value,
            right_value: p.right_value,
            left: Box::new(build_bsp(&p.left, sectors, world, warnings)),
            right: Box::new(build_bsp(&p.right, sectors, world, warnings)),
        },
        Sector::Atomic(ws) => {
            let i = sectors.len();
            let what = format!("world sector {i}");
            let mut g = DrawGeometry {
                flags: world.format,
                positions: ws.vertices.clone(),
                ..Default::default()
            };
            let n = g.positions.len();
            if world.is_native() {
                warnings.push(format!("{what}: native world data; not drawn"));
            } else {
                if world.format & flags::NORMALS != 0 {
                    let normals: Vec<Vec3> =
                        (0..n).map(|k| ws.normal(k).unwrap_or(Vec3::ZERO)).collect();
                    if ws.normals.as_ref().is_some_and(|v| v.len() == n) {
                        g.normals = Some(normals);
                    }
                }
                if world.format & flags::PRELIT != 0 {
                    if let Some(p) = ws.prelit.as_ref().filter(|p| p.len() == n) {
                        g.prelit = Some(p.clone());
                    }
                }
                if let Some(uv) = ws.tex_coords.first().filter(|u| u.len() == n) {
                    g.uvs = Some(uv.iter().map(|c| Vec2::new(c.u, c.v)).collect());
                    if let Some(uv) = ws.tex_coords.get(1).filter(|u| u.len() == n) {
                        g.uvs2 = Some(uv.iter().map(|c| Vec2::new(c.u, c.v)).collect());
                    }
                }
                let tris: Vec<([u32; 3], usize)> = match ws.mesh_header() {
                    Some(h) if !h.meshes.is_empty() => mesh_header_triangles(h),
                    _ => {
                        let mut v: Vec<([u32; 3], usize)> = (0..ws.triangles_raw.len())
                            .filter_map(|k| ws.triangle(k))
                            .map(|(t, m)| (t.map(u32::from), usize::from(m)))
                            .collect();
                        v.sort_by_key(|t| t.1);
                        v
                    }
                };
                g.set_triangles(tris, warnings, &what);
            }
            sectors.push(DrawSector {
                geometry: g,
                bbox: ws.bbox(),
                enabled: true,
                matfx: rw_fx::matfx::world_sector_query_effects(ws),
            });
            Bsp::Leaf(i)
        }
    }
}
