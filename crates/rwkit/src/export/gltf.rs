//! glTF 2.0 export of a clump (`rwkit export gltf`): frames, atomics' geometry, materials and
//! textures, the RpSkin skin on the RpHAnim hierarchy, and `.anm` animations, written as one
//! self-contained binary glTF (`.glb`).
//!
//! The mapping:
//!
//! * every `RwFrame` becomes a node (children as in the frame tree) whose translation,
//!   rotation and scale are the frame's modelling matrix decomposed; RenderWare's row-vector
//!   matrices (rows right, up, at, pos; `p' = p·M`) are the transposes of glTF's column-vector
//!   ones, so right/up/at are the columns of the rotation-and-scale part;
//! * every atomic becomes a mesh with one primitive per material of its geometry (first
//!   morph target): `POSITION` (with bounds), `NORMAL` (normalised; zero normals take the
//!   average of the faces around the vertex), every UV set as `TEXCOORD_n` (v unchanged: in
//!   both, v = 0 is the image's top row), prelight colours as `COLOR_0`, and for skinned
//!   geometry `JOINTS_0`/`WEIGHTS_0`. An unskinned atomic's mesh hangs on its frame's node;
//!   a skinned one sits on a node of its own at the scene root (glTF ignores a skinned mesh
//!   node's transform: joints place it);
//! * materials: the material colour (when the geometry modulates by it) as
//!   `baseColorFactor`, converted from sRGB to linear like the prelight colours; the texture,
//!   found as RenderWare's `RwTextureRead` finds it (texture dictionaries given, then images
//!   next to the clump), embedded as PNG, with a sampler from the texture's filter and
//!   addressing modes; not metallic, fully rough; `BLEND` when anything carries alpha;
//! * the hierarchy's nodes are the skin's joints, in node (= bone) order, with the skin's
//!   inverse bone matrices as inverse bind matrices (the same matrices transposed:
//!   RenderWare skins `v·IBM·M_bone`, glTF `M_bone·IBM·v`);
//! * each animation becomes a glTF animation of rotation and translation channels;
//! * a geometry's RpMorph targets become glTF morph targets (deltas to target 0, the base
//!   mesh) and its interpolators an animation "morph" of `weights` channels on the nodes
//!   of its atomics ([`super::gltf_morph`]).
//!
//! Coordinates are kept as they are (RenderWare and glTF are both right-handed); with
//! [`UpAxis::Z`] a root node turns a Z-up clump into glTF's Y-up.

use std::collections::{BTreeMap, HashMap};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Mat3, Quat, Vec3};
use gltf_json as json;
use json::accessor::{ComponentType, Type};
use json::buffer::Target;
use json::material::{AlphaMode, PbrBaseColorFactor, PbrMetallicRoughness, StrengthFactor};
use json::mesh::{Mode, Primitive, Semantic};
use json::scene::UnitQuaternion;
use json::texture::{MagFilter, MinFilter, WrappingMode};
use json::validation::Checked::Valid;
use json::{Index, Root};
use rw_anim::dmorph::DMorphAnimation;
use rw_anim::hanim::{self, NodeInfo};
use rw_anim::skin::{self, Skin};
use rw_core::clump::Clump;
use rw_core::frame::{FrameId, Frames};
use rw_core::geometry::{flags as gflags, Geometry};
use rw_core::image::{Image, ImageFormats, ImagePath};
use rw_core::texture::Texture;
use rw_core::texture_read::{LoadedTexture, TextureDictionary, TextureReader};
use rw_core::types::{Rgba, RwMatrix};
use rw_core::{Engine, RwFile};

use super::glb::{self, AccessorSpec, BinBuffer};
use super::gltf_anim;
use super::gltf_morph::{self, MeshMorph, WeightsAnimation};

/// The plugin ID of the Rockstar frame-name chunk (a frame extension holding the frame's
/// name as plain bytes).
const FRAME_NAME_PLUGIN_ID: u32 = 0x0253_F2FE;

/// Below this length a scale axis counts as zero (its rotation cannot be recovered).
const MIN_AXIS_LENGTH: f32 = 1e-12;

/// Which axis of the clump points up.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum UpAxis {
    /// +Y (RenderWare's SDK examples, and glTF): coordinates are kept.
    #[default]
    Y,
    /// +Z (GTA's world, vehicles and buildings): a root node rotates −90° about X. (GTA's
    /// skinned peds need no turn: their frames' bind pose already stands them along +Y.)
    Z,
}

/// What to export.
#[derive(Debug, Clone, Default)]
pub struct Options {
    /// The clump (`.dff`).
    pub input: PathBuf,
    /// Animations (`.anm`) for the clump's hierarchy, in order.
    pub anims: Vec<PathBuf>,
    /// Folders searched for texture images after the clump's own folder, its `textures/`
    /// folder and the folder named like the clump.
    pub texture_dirs: Vec<PathBuf>,
    /// Texture dictionaries searched before any image file (besides `<clump>.txd`, which
    /// is used when present).
    pub txds: Vec<PathBuf>,
    /// The clump's up axis.
    pub up: UpAxis,
    /// A DMorph animation (`.dma`) played on the clump's delta-morph targets, exported as
    /// `weights` channels.
    pub dma: Option<PathBuf>,
}

/// Counts of what an export wrote.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Summary {
    /// glTF nodes (frames, mesh nodes, the up-axis root).
    pub nodes: usize,
    /// Meshes (one per distinct geometry).
    pub meshes: usize,
    /// Materials.
    pub materials: usize,
    /// Embedded images.
    pub images: usize,
    /// Skins.
    pub skins: usize,
    /// Joints of the hierarchy (0 without one).
    pub joints: usize,
    /// Animations.
    pub animations: usize,
    /// Animation channels, all animations together.
    pub channels: usize,
}

/// The result of an export: the `.glb` bytes, what they hold, and the warnings (things
/// exported approximately or left out).
#[derive(Debug, Clone, Default)]
pub struct Exported {
    /// The `.glb` file.
    pub glb: Vec<u8>,
    /// What it holds.
    pub summary: Summary,
    /// One line per problem that did not stop the export.
    pub warnings: Vec<String>,
}

/// Exports the clump `opts.input` with its animations as `.glb` bytes. Errors: an unreadable
/// or invalid clump or animation, a file without a clump, animations without a hierarchy.
pub fn export(opts: &Options) -> Result<Exported, String> {
    let input = opts.input.display().to_string();
    let bytes = std::fs::read(&opts.input).map_err(|e| format!("{input}: {e}"))?;
    let engine = crate::plugins::engine()?;
    let mut file = RwFile::read(&bytes, &engine)
        .map_err(|e| format!("{input}: {e}"))?
        .file;
    let clump = file
        .clump_mut()
        .ok_or_else(|| format!("{input}: no clump in the file"))?;
    let mut b = Builder::new(texture_reader(opts)?);
    if let Some(path) = &opts.dma {
        let a = DMorphAnimation::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
        b.dma = Some(Arc::new(a));
    }
    b.build(clump, opts)?;
    b.finish()
}

/// The texture lookup: the given dictionaries and `<dir>/<stem>.txd` as the current
/// dictionary, then images in `<dir>`, `<dir>/textures`, `<dir>/<stem>` (the SDK viewers'
/// places) and the given folders.
fn texture_reader(opts: &Options) -> Result<TextureReader, String> {
    let dir = match opts.input.parent() {
        Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let stem = opts
        .input
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut dirs = vec![dir.clone(), dir.join("textures")];
    if !stem.is_empty() {
        dirs.push(dir.join(&stem));
    }
    dirs.extend(opts.texture_dirs.iter().cloned());
    let mut reader = TextureReader::with_path("");
    reader.images.path = ImagePath::from_dirs(dirs);
    let mut dict = TextureDictionary::new();
    let mut txds = opts.txds.clone();
    let own = dir.join(format!("{stem}.txd"));
    if !stem.is_empty() && own.is_file() && !txds.contains(&own) {
        txds.push(own);
    }
    for path in &txds {
        let name = path.display();
        let bytes = std::fs::read(path).map_err(|e| format!("{name}: {e}"))?;
        let f = RwFile::read(&bytes, &Engine::default())
            .map_err(|e| format!("{name}: {e}"))?
            .file;
        let d = f
            .tex_dictionary()
            .ok_or_else(|| format!("{name}: no texture dictionary in the file"))?;
        let (loaded, _skipped) = TextureDictionary::from_stream(d);
        for t in loaded.textures() {
            dict.add_texture(Arc::clone(t));
        }
    }
    reader.current = Some(dict);
    Ok(reader)
}

/// The hierarchy of the clump as the export needs it.
struct HierarchyInfo {
    /// The nodes, attached to their frames (`RpHAnimHierarchyAttach`).
    nodes: Vec<NodeInfo>,
    /// Each node's parent node, from the push/pop flags (`None` when they are broken).
    parents: Option<Vec<Option<usize>>>,
    /// The frame carrying the hierarchy.
    frame: FrameId,
}

/// The document being built.
struct Builder {
    root: Root,
    bin: BinBuffer,
    warnings: Vec<String>,
    reader: TextureReader,
    /// glTF node of each frame.
    frame_nodes: HashMap<FrameId, u32>,
    /// Parent of each glTF node.
    node_parent: Vec<Option<u32>>,
    /// Nodes at the scene root.
    scene_nodes: Vec<u32>,
    /// glTF texture by (lower-case name, filter/addressing word); `None`: not found.
    textures: HashMap<(String, u32), Option<u32>>,
    /// glTF image by lower-case texture name and whether it has alpha.
    images: HashMap<String, Option<(u32, bool)>>,
    /// glTF mesh by geometry (index in the clump's list, or `usize::MAX - atomic` inline).
    meshes: HashMap<usize, Option<u32>>,
    /// glTF skin by inverse bind matrices (bit patterns).
    skins: Vec<(Vec<u32>, u32)>,
    /// glTF node of each hierarchy node (the joints).
    joints: Vec<u32>,
    /// The morph weights animation of each mesh key (geometries with morph animation).
    mesh_weights: HashMap<usize, WeightsAnimation>,
    /// `(node, mesh key)` of every node showing a mesh with a weights animation.
    weight_nodes: Vec<(u32, usize)>,
    /// The DMorph animation for delta-morph targets (`--dma`).
    dma: Option<Arc<DMorphAnimation>>,
    summary: Summary,
}

impl Builder {
    fn new(reader: TextureReader) -> Builder {
        let root = Root {
            asset: json::Asset {
                generator: Some(format!("rwkit {}", env!("CARGO_PKG_VERSION"))),
                version: "2.0".to_string(),
                ..Default::default()
            },
            ..Default::default()
        };
        Builder {
            root,
            bin: BinBuffer::default(),
            warnings: Vec::new(),
            reader,
            frame_nodes: HashMap::new(),
            node_parent: Vec::new(),
            scene_nodes: Vec::new(),
            textures: HashMap::new(),
            images: HashMap::new(),
            meshes: HashMap::new(),
            skins: Vec::new(),
            joints: Vec::new(),
            mesh_weights: HashMap::new(),
            dma: None,
            weight_nodes: Vec::new(),
            summary: Summary::default(),
        }
    }

    fn warn(&mut self, msg: impl Into<String>) {
        self.warnings.push(msg.into());
    }

    /// Adds a node under `parent` (or at the scene root).
    fn push_node(&mut self, node: json::Node, parent: Option<u32>) -> u32 {
        let i = self.root.push(node).value() as u32;
        self.node_parent.push(parent);
        match parent {
            Some(p) => {
                if let Some(n) = self.root.nodes.get_mut(p as usize) {
                    n.children.get_or_insert_with(Vec::new).push(Index::new(i));
                }
            }
            None => self.scene_nodes.push(i),
        }
        i
    }

    fn build(&mut self, clump: &mut Clump, opts: &Options) -> Result<(), String> {
        let hierarchy = self.attach_hierarchy(clump);
        self.add_frames(&clump.frames);
        if let Some(h) = &hierarchy {
            self.add_joints(h, &clump.frames);
        }
        for i in 0..clump.atomics.len() {
            self.add_atomic(clump, i, hierarchy.is_some());
        }
        self.add_morph_animation();
        for path in &opts.anims {
            let h = hierarchy.as_ref().ok_or_else(|| {
                format!(
                    "{}: the clump has no HAnim hierarchy to animate",
                    path.display()
                )
            })?;
            let tracks = gltf_anim::read_tracks(path, h.nodes.len())?;
            let name = path
                .file_stem()
                .map_or_else(|| "animation".into(), |s| s.to_string_lossy().into_owned());
            let joints = self.joints.clone();
            let n =
                gltf_anim::add_animation(&mut self.root, &mut self.bin, &name, &tracks, &joints);
            self.summary.channels += n;
            if n > 0 {
                self.summary.animations += 1;
            }
        }
        if opts.up == UpAxis::Z {
            let h = std::f32::consts::FRAC_1_SQRT_2;
            // Skinned mesh nodes stay at the root: joints place them, parents would not.
            let (skinned, top): (Vec<u32>, Vec<u32>) = std::mem::take(&mut self.scene_nodes)
                .into_iter()
                .partition(|&i| {
                    self.root
                        .nodes
                        .get(i as usize)
                        .is_some_and(|n| n.skin.is_some())
                });
            self.scene_nodes = skinned;
            let up = self.push_node(
                json::Node {
                    name: Some("Z-up to Y-up".into()),
                    rotation: Some(UnitQuaternion([-h, 0.0, 0.0, h])),
                    children: Some(top.iter().map(|&i| Index::new(i)).collect()),
                    ..Default::default()
                },
                None,
            );
            for i in top {
                if let Some(p) = self.node_parent.get_mut(i as usize) {
                    *p = Some(up);
                }
            }
        }
        if self.scene_nodes.is_empty() {
            self.push_node(
                json::Node {
                    name: Some("empty clump".into()),
                    ..Default::default()
                },
                None,
            );
        }
        let nodes = self.scene_nodes.iter().map(|&i| Index::new(i)).collect();
        let scene = self.root.push(json::Scene {
            extensions: None,
            extras: Default::default(),
            name: opts
                .input
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned()),
            nodes,
        });
        self.root.scene = Some(scene);
        Ok(())
    }

    /// Finds the clump's hierarchy and attaches it to the frames.
    fn attach_hierarchy(&mut self, clump: &mut Clump) -> Option<HierarchyInfo> {
        let frame = hanim::clump_find_hierarchy(clump)?;
        let r = hanim::with_frame_hierarchy(&mut clump.frames, frame, |h, frames| {
            h.attach(frames)?;
            Ok((h.nodes().to_vec(), h.parent_indices().ok()))
        });
        match r {
            Ok((nodes, parents)) => {
                if parents.is_none() {
                    self.warn("the hierarchy's push/pop flags are broken");
                }
                Some(HierarchyInfo {
                    nodes,
                    parents,
                    frame,
                })
            }
            Err(e) => {
                self.warn(format!("the hierarchy could not be attached: {e}"));
                None
            }
        }
    }

    /// One node per frame, in pre-order from each root frame.
    fn add_frames(&mut self, frames: &Frames) {
        let mut roots: Vec<FrameId> = frames.roots().collect();
        roots.sort();
        for r in roots {
            let mut stack = vec![(r, None)];
            while let Some((f, parent)) = stack.pop() {
                let Some(frame) = frames.get(f) else { continue };
                let mut node = json::Node {
                    name: Some(frame_name(frames, f)),
                    ..Default::default()
                };
                if !set_transform(&mut node, frame.modelling()) {
                    self.warn(format!(
                        "frame {}: non-finite matrix, exported as the identity",
                        f.0
                    ));
                }
                let i = self.push_node(node, parent);
                self.frame_nodes.insert(f, i);
                for &c in frame.children().iter().rev() {
                    stack.push((c, Some(i)));
                }
            }
        }
    }

    /// The joints: each hierarchy node's frame node, or a node of its own for a node without
    /// a frame (or whose frame an earlier node already has).
    fn add_joints(&mut self, h: &HierarchyInfo, frames: &Frames) {
        let mut used: HashMap<u32, usize> = HashMap::new();
        for (i, n) in h.nodes.iter().enumerate() {
            let node = n.frame.and_then(|f| self.frame_nodes.get(&f).copied());
            let joint = match node {
                Some(j) if !used.contains_key(&j) => j,
                _ => {
                    let parent = h
                        .parents
                        .as_ref()
                        .and_then(|p| p.get(i).copied().flatten())
                        .and_then(|p| self.joints.get(p).copied())
                        .or_else(|| self.frame_nodes.get(&h.frame).copied());
                    self.warn(format!(
                        "hierarchy node {i} (ID {}) has no frame of its own; its joint is a \
                         new node",
                        n.id
                    ));
                    self.push_node(
                        json::Node {
                            name: Some(format!("bone {} (no frame)", n.id)),
                            ..Default::default()
                        },
                        parent,
                    )
                }
            };
            used.insert(joint, i);
            self.joints.push(joint);
        }
        // The skeleton's shape comes from the frames; say so when the push/pop flags
        // describe another tree.
        if let Some(parents) = &h.parents {
            for (i, p) in parents.iter().enumerate() {
                let want = p.and_then(|p| h.nodes.get(p)?.frame);
                let have = h.nodes[i]
                    .frame
                    .and_then(|f| frames.parent(f).ok().flatten());
                if p.is_some() && want.is_some() && want != have {
                    self.warn(format!(
                        "hierarchy node {i}: its parent node's frame is not its frame's \
                         parent; the glTF skeleton follows the frames"
                    ));
                    break;
                }
            }
        }
        self.summary.joints = self.joints.len();
    }

    /// The mesh of atomic `i`, on its frame's node (unskinned) or a root node (skinned).
    fn add_atomic(&mut self, clump: &Clump, i: usize, has_hierarchy: bool) {
        let Some(atomic) = clump.atomics.get(i) else {
            return;
        };
        let Some(geometry) = clump.atomic_geometry(i) else {
            self.warn(format!("atomic {i}: no geometry"));
            return;
        };
        let key = match atomic.inline_geometry {
            Some(_) => usize::MAX - i,
            None => usize::try_from(atomic.geometry).unwrap_or(usize::MAX),
        };
        let skin = skin::geometry_get_skin(geometry).filter(|_| has_hierarchy);
        if skin::geometry_get_skin(geometry).is_some() && !has_hierarchy {
            self.warn(format!(
                "atomic {i}: skinned geometry without a hierarchy, exported unskinned"
            ));
        }
        let mesh = match self.meshes.get(&key) {
            Some(m) => *m,
            None => {
                let morph = match gltf_morph::rpmorph(geometry) {
                    Some(m) => Some(m),
                    None => match gltf_morph::dmorph(geometry, self.dma.as_ref()) {
                        Ok(m) => m,
                        Err(e) => {
                            self.warn(format!("atomic {i}: delta targets not exported: {e}"));
                            None
                        }
                    },
                };
                let m = self.add_mesh(geometry, skin, morph.as_ref(), &format!("atomic {i}"));
                self.meshes.insert(key, m);
                if let Some(a) = morph.and_then(|m| m.animation).filter(|_| m.is_some()) {
                    self.mesh_weights.insert(key, a);
                }
                m
            }
        };
        let Some(mesh) = mesh else { return };
        let frame = u32::try_from(atomic.frame).ok().map(FrameId);
        let frame_node = frame.and_then(|f| self.frame_nodes.get(&f).copied());
        let name = frame.map_or_else(
            || format!("atomic {i}"),
            |f| format!("{} atomic {i}", frame_name(&clump.frames, f)),
        );
        let skin_index = skin.and_then(|s| self.skin_for(s, &format!("atomic {i}")));
        let node = match skin_index {
            Some(s) => self.push_node(
                json::Node {
                    name: Some(name),
                    mesh: Some(Index::new(mesh)),
                    skin: Some(Index::new(s)),
                    ..Default::default()
                },
                None,
            ),
            None => {
                if frame_node.is_none() {
                    self.warn(format!(
                        "atomic {i}: frame {} does not exist; its mesh is at the root",
                        atomic.frame
                    ));
                }
                let free = frame_node.filter(|&n| {
                    self.root
                        .nodes
                        .get(n as usize)
                        .is_some_and(|n| n.mesh.is_none())
                });
                match free {
                    Some(n) => {
                        if let Some(node) = self.root.nodes.get_mut(n as usize) {
                            node.mesh = Some(Index::new(mesh));
                        }
                        n
                    }
                    None => self.push_node(
                        json::Node {
                            name: Some(name),
                            mesh: Some(Index::new(mesh)),
                            ..Default::default()
                        },
                        frame_node,
                    ),
                }
            }
        };
        if self.mesh_weights.contains_key(&key) {
            self.weight_nodes.push((node, key));
        }
    }

    /// The animation "morph": a `weights` channel on every node showing a mesh whose morph
    /// targets are animated.
    fn add_morph_animation(&mut self) {
        let channels: Vec<(u32, &WeightsAnimation)> = self
            .weight_nodes
            .iter()
            .filter_map(|(node, key)| Some((*node, self.mesh_weights.get(key)?)))
            .collect();
        let n =
            gltf_morph::add_weights_animation(&mut self.root, &mut self.bin, "morph", &channels);
        self.summary.channels += n;
        if n > 0 {
            self.summary.animations += 1;
        }
    }

    /// The glTF skin for a geometry's skin: joints in hierarchy order, its inverse bone
    /// matrices (identity for joints past its bones). `None` (with a warning) when the skin
    /// has more bones than the hierarchy has nodes.
    fn skin_for(&mut self, s: &Skin, what: &str) -> Option<u32> {
        let joints = self.joints.len();
        if s.num_bones() > joints {
            self.warn(format!(
                "{what}: a skin of {} bones on a hierarchy of {joints} nodes, exported unskinned",
                s.num_bones()
            ));
            return None;
        }
        let mut bad = false;
        let ibms: Vec<[f32; 16]> = (0..joints)
            .map(|j| match s.skin_to_bone_matrices().get(j) {
                Some(m) => {
                    let a = m.to_mat4().to_cols_array();
                    if a.iter().all(|x| x.is_finite()) {
                        a
                    } else {
                        bad = true;
                        glam::Mat4::IDENTITY.to_cols_array()
                    }
                }
                None => glam::Mat4::IDENTITY.to_cols_array(),
            })
            .collect();
        if bad {
            self.warn(format!(
                "{what}: non-finite inverse bone matrices replaced by the identity"
            ));
        }
        let bits: Vec<u32> = ibms.iter().flatten().map(|x| x.to_bits()).collect();
        if let Some((_, i)) = self.skins.iter().find(|(b, _)| *b == bits) {
            return Some(*i);
        }
        let ibm = self.bin.floats(&mut self.root, &ibms, false, None);
        let skeleton = self.joints.first().copied().filter(|&r| {
            self.joints
                .iter()
                .all(|&j| is_ancestor_or_self(&self.node_parent, r, j))
        });
        let i = self
            .root
            .push(json::Skin {
                extensions: None,
                extras: Default::default(),
                inverse_bind_matrices: Some(ibm),
                joints: self.joints.iter().map(|&j| Index::new(j)).collect(),
                name: Some(format!("skin {}", self.skins.len())),
                skeleton: skeleton.map(Index::new),
            })
            .value() as u32;
        self.skins.push((bits, i));
        self.summary.skins += 1;
        Some(i)
    }

    /// The mesh of a geometry (first morph target, with `morph`'s targets as glTF morph
    /// targets), `None` (with a warning) when it has no vertices or no triangles.
    fn add_mesh(
        &mut self,
        g: &Geometry,
        skin: Option<&Skin>,
        morph: Option<&MeshMorph>,
        what: &str,
    ) -> Option<u32> {
        let Some(target) = g.morph_targets.first() else {
            self.warn(format!("{what}: geometry without vertices, skipped"));
            return None;
        };
        let positions = &target.vertices;
        let n = positions.len();
        if n == 0 {
            self.warn(format!("{what}: geometry without vertices, skipped"));
            return None;
        }
        if g.morph_targets.len() > 1 && morph.is_none() {
            self.warn(format!(
                "{what}: {} morph targets; only the first is exported",
                g.morph_targets.len()
            ));
        }
        // Triangles by material slot.
        let triangles = geometry_triangles(g);
        let mut by_slot: BTreeMap<usize, Vec<[u32; 3]>> = BTreeMap::new();
        let mut out_of_range = 0usize;
        for (v, slot) in &triangles {
            if v.iter().any(|&i| i as usize >= n) {
                out_of_range += 1;
                continue;
            }
            if v[0] == v[1] || v[1] == v[2] || v[0] == v[2] {
                continue;
            }
            by_slot.entry(*slot).or_default().push(*v);
        }
        if out_of_range > 0 {
            self.warn(format!(
                "{what}: {out_of_range} triangles name vertices past the {n} of the geometry, \
                 skipped"
            ));
        }
        if by_slot.is_empty() {
            self.warn(format!("{what}: geometry without triangles, skipped"));
            return None;
        }

        let mut attributes = BTreeMap::new();
        let mut bad_values = false;
        let pos: Vec<[f32; 3]> = positions
            .iter()
            .map(|p| finite_or(p.to_array(), [0.0; 3], &mut bad_values))
            .collect();
        let a = self
            .bin
            .floats(&mut self.root, &pos, true, Some(Target::ArrayBuffer));
        attributes.insert(Valid(Semantic::Positions), a);

        if target.normals.len() == n {
            let all: Vec<[u32; 3]> = by_slot.values().flatten().copied().collect();
            let (normals, fixed) = unit_normals(&target.normals, &pos, &all);
            if fixed > 0 {
                self.warn(format!(
                    "{what}: {fixed} zero or invalid normals replaced by their faces' normal"
                ));
            }
            let a = self
                .bin
                .floats(&mut self.root, &normals, false, Some(Target::ArrayBuffer));
            attributes.insert(Valid(Semantic::Normals), a);
        } else if !target.normals.is_empty() {
            self.warn(format!(
                "{what}: normal count is not the vertex count, omitted"
            ));
        }

        for (set, uvs) in g.tex_coords.iter().enumerate() {
            if uvs.len() != n {
                if !uvs.is_empty() {
                    self.warn(format!(
                        "{what}: UV set {set} has the wrong length, omitted"
                    ));
                }
                continue;
            }
            let uv: Vec<[f32; 2]> = uvs
                .iter()
                .map(|t| finite_or([t.u, t.v], [0.0; 2], &mut bad_values))
                .collect();
            let a = self
                .bin
                .floats(&mut self.root, &uv, false, Some(Target::ArrayBuffer));
            attributes.insert(Valid(Semantic::TexCoords(set as u32)), a);
        }

        let mut prelit_alpha = false;
        if let Some(prelit) = g.prelit.as_ref().filter(|p| p.len() == n) {
            prelit_alpha = prelit.iter().any(|c| c.a < 255);
            let colours: Vec<[f32; 4]> = prelit.iter().map(linear_rgba).collect();
            let a = self
                .bin
                .floats(&mut self.root, &colours, false, Some(Target::ArrayBuffer));
            attributes.insert(Valid(Semantic::Colors(0)), a);
        }

        if let Some(s) = skin {
            if s.num_vertices() == n && s.num_bones() <= self.joints.len() {
                let (joints, weights, fixed) = skin_attributes(s, self.joints.len());
                if fixed > 0 {
                    self.warn(format!(
                        "{what}: {fixed} vertices without a valid bone weight are bound to \
                         joint 0"
                    ));
                }
                let a = self.bin.accessor(
                    &mut self.root,
                    &joints.concat(),
                    n,
                    AccessorSpec::new(Type::Vec4, ComponentType::U8),
                    Some(Target::ArrayBuffer),
                );
                attributes.insert(Valid(Semantic::Joints(0)), a);
                let a = self
                    .bin
                    .floats(&mut self.root, &weights, false, Some(Target::ArrayBuffer));
                attributes.insert(Valid(Semantic::Weights(0)), a);
            } else if s.num_vertices() != n {
                self.warn(format!(
                    "{what}: the skin has {} vertices, the geometry {n}",
                    s.num_vertices()
                ));
            }
        }
        if bad_values {
            self.warn(format!("{what}: non-finite vertex values replaced by 0"));
        }
        let has_normals = attributes.contains_key(&Valid(Semantic::Normals));
        let targets = morph.map(|m| self.add_morph_targets(m, n, has_normals, what));

        let modulate = g.format & gflags::MODULATE_MATERIAL_COLOR != 0;
        let mut material_cache: HashMap<usize, Option<u32>> = HashMap::new();
        let mut primitives = Vec::new();
        for (slot, tris) in by_slot {
            let material = match g.materials.slots.get(slot) {
                Some(&m) => match material_cache.get(&m) {
                    Some(x) => *x,
                    None => {
                        let x = g
                            .materials
                            .materials
                            .get(m)
                            .map(|mat| self.add_material(mat, modulate, prelit_alpha, what));
                        material_cache.insert(m, x);
                        x
                    }
                },
                None => None,
            };
            let indices = self.add_indices(&tris, n);
            primitives.push(Primitive {
                attributes: attributes.clone(),
                extensions: None,
                extras: Default::default(),
                indices: Some(indices),
                material: material.map(Index::new),
                mode: Valid(Mode::Triangles),
                targets: targets.clone(),
            });
        }
        let mesh = self
            .root
            .push(json::Mesh {
                extensions: None,
                extras: morph.and_then(target_names),
                name: Some(what.to_string()),
                primitives,
                weights: targets.as_ref().map(|t| vec![0.0; t.len()]),
            })
            .value() as u32;
        self.summary.meshes += 1;
        Some(mesh)
    }

    /// The glTF morph targets of a mesh of `n` vertices: a POSITION accessor (with bounds)
    /// per target and, when the base has normals, a NORMAL one (zero deltas for a target
    /// without normals). Targets of the wrong length get zero deltas (with a warning).
    fn add_morph_targets(
        &mut self,
        m: &MeshMorph,
        n: usize,
        has_normals: bool,
        what: &str,
    ) -> Vec<json::mesh::MorphTarget> {
        let mut out = Vec::with_capacity(m.targets.len());
        for t in &m.targets {
            let fit = |d: Option<&Vec<[f32; 3]>>| match d {
                Some(d) if d.len() == n => (d.clone(), true),
                Some(_) => (vec![[0.0; 3]; n], false),
                None => (vec![[0.0; 3]; n], true),
            };
            let (positions, ok_p) = fit(Some(&t.positions));
            let (normals, ok_n) = fit(t.normals.as_ref());
            if !ok_p || !ok_n {
                self.warn(format!(
                    "{what}: {} does not have the base's {n} vertices; exported as zero deltas",
                    t.name
                ));
            }
            let positions =
                Some(
                    self.bin
                        .floats(&mut self.root, &positions, true, Some(Target::ArrayBuffer)),
                );
            let normals = has_normals.then(|| {
                self.bin
                    .floats(&mut self.root, &normals, false, Some(Target::ArrayBuffer))
            });
            out.push(json::mesh::MorphTarget {
                positions,
                normals,
                tangents: None,
            });
        }
        out
    }

    /// An index accessor (`UNSIGNED_SHORT` when every index fits below the restart value).
    fn add_indices(&mut self, tris: &[[u32; 3]], vertices: usize) -> Index<json::Accessor> {
        let flat = tris.iter().flatten();
        let (bytes, component) = if vertices <= usize::from(u16::MAX) {
            let b: Vec<u8> = flat.flat_map(|&i| (i as u16).to_le_bytes()).collect();
            (b, ComponentType::U16)
        } else {
            let b: Vec<u8> = flat.flat_map(|&i| i.to_le_bytes()).collect();
            (b, ComponentType::U32)
        };
        self.bin.accessor(
            &mut self.root,
            &bytes,
            tris.len() * 3,
            AccessorSpec::new(Type::Scalar, component),
            Some(Target::ElementArrayBuffer),
        )
    }

    /// A glTF material for an RpMaterial.
    fn add_material(
        &mut self,
        m: &rw_core::material::Material,
        modulate: bool,
        vertex_alpha: bool,
        what: &str,
    ) -> u32 {
        let colour = if modulate {
            m.color
        } else {
            Rgba::new(255, 255, 255, 255)
        };
        let texture = m.texture.as_ref().and_then(|t| self.texture_for(t, what));
        let texture_alpha = texture.is_some_and(|(_, a)| a);
        let blend = colour.a < 255 || texture_alpha || vertex_alpha;
        let name = m
            .texture
            .as_ref()
            .map(|t| t.name.text())
            .filter(|n| !n.is_empty())
            .unwrap_or_else(|| format!("material {}", self.root.materials.len()));
        let material = json::Material {
            alpha_mode: Valid(if blend {
                AlphaMode::Blend
            } else {
                AlphaMode::Opaque
            }),
            name: Some(name),
            pbr_metallic_roughness: PbrMetallicRoughness {
                base_color_factor: PbrBaseColorFactor(linear_rgba(&colour)),
                base_color_texture: texture.map(|(t, _)| json::texture::Info {
                    index: Index::new(t),
                    tex_coord: 0,
                    extensions: None,
                    extras: Default::default(),
                }),
                metallic_factor: StrengthFactor(0.0),
                roughness_factor: StrengthFactor(1.0),
                ..Default::default()
            },
            ..Default::default()
        };
        self.summary.materials += 1;
        self.root.push(material).value() as u32
    }

    /// The glTF texture of an RwTexture and whether its image has alpha; `None` (with a
    /// warning, once per name) when no image is found.
    fn texture_for(&mut self, t: &Texture, what: &str) -> Option<(u32, bool)> {
        let name = t.name.text();
        let lower = name.to_lowercase();
        let key = (lower.clone(), t.filter_addressing);
        let image = match self.images.get(&lower) {
            Some(i) => *i,
            None => {
                let i = match self.reader.resolve(t) {
                    Some(loaded) => self.add_image(&loaded, &name),
                    None => {
                        self.warn(format!(
                            "{what}: texture \"{name}\" not found (no image or dictionary \
                             entry); its material has no texture"
                        ));
                        None
                    }
                };
                self.images.insert(lower, i);
                i
            }
        };
        let (image, alpha) = image?;
        if let Some(t) = self.textures.get(&key) {
            return t.map(|t| (t, alpha));
        }
        let sampler = self.root.push(json::texture::Sampler {
            mag_filter: Some(Valid(mag_filter(t.filter_mode()))),
            min_filter: Some(Valid(min_filter(t.filter_mode()))),
            name: None,
            wrap_s: Valid(wrap(t.address_u())),
            wrap_t: Valid(wrap(t.address_v())),
            extensions: None,
            extras: Default::default(),
        });
        let texture = self
            .root
            .push(json::Texture {
                name: Some(name),
                sampler: Some(sampler),
                source: Index::new(image),
                extensions: None,
                extras: Default::default(),
            })
            .value() as u32;
        self.textures.insert(key, Some(texture));
        Some((texture, alpha))
    }

    /// Embeds level 0 of a loaded texture as a PNG image.
    fn add_image(&mut self, t: &LoadedTexture, name: &str) -> Option<(u32, bool)> {
        let png = t.raster.lock(0).and_then(Image::from_rgba).and_then(|img| {
            let formats = ImageFormats::default();
            let write = formats
                .find("png")
                .and_then(|f| f.write)
                .ok_or_else(|| rw_core::Error::usage("no PNG writer"))?;
            Ok((write(&img)?, img.has_alpha()))
        });
        match png {
            Ok((bytes, alpha)) => {
                let view = self.bin.view(&mut self.root, &bytes, None);
                let i = self
                    .root
                    .push(json::Image {
                        buffer_view: Some(view),
                        mime_type: Some(json::image::MimeType("image/png".into())),
                        name: Some(name.to_string()),
                        uri: None,
                        extensions: None,
                        extras: Default::default(),
                    })
                    .value() as u32;
                self.summary.images += 1;
                Some((i, alpha))
            }
            Err(e) => {
                self.warn(format!("texture \"{name}\": {e}; left out"));
                None
            }
        }
    }

    /// The `.glb` bytes.
    fn finish(mut self) -> Result<Exported, String> {
        if !self.bin.is_empty() {
            self.root.buffers.push(json::Buffer {
                byte_length: json::validation::USize64::from(self.bin.len().next_multiple_of(4)),
                name: None,
                uri: None,
                extensions: None,
                extras: Default::default(),
            });
        }
        self.summary.nodes = self.root.nodes.len();
        let json = serde_json::to_vec(&self.root).map_err(|e| e.to_string())?;
        let glb = glb::container(&json, &self.bin.into_bytes())?;
        Ok(Exported {
            glb,
            summary: self.summary,
            warnings: self.warnings,
        })
    }
}

/// A frame's name: its Rockstar frame-name chunk, else `frame N` (with the HAnim ID of a
/// bone frame).
fn frame_name(frames: &Frames, f: FrameId) -> String {
    let Some(frame) = frames.get(f) else {
        return format!("frame {}", f.0);
    };
    if let Some(raw) = frame.extension.raw(FRAME_NAME_PLUGIN_ID) {
        let end = raw.iter().position(|&b| b == 0).unwrap_or(raw.len());
        let name = String::from_utf8_lossy(&raw[..end]).trim().to_string();
        if !name.is_empty() {
            return name;
        }
    }
    match hanim::frame_get_id(frames, f) {
        Ok(id) if id != -1 => format!("frame {} (bone {id})", f.0),
        _ => format!("frame {}", f.0),
    }
}

/// Sets a node's translation, rotation and scale from a modelling matrix (identity parts
/// left out). Returns false (and leaves the identity) for a non-finite matrix.
fn set_transform(node: &mut json::Node, m: &RwMatrix) -> bool {
    let Some((t, r, s)) = decompose(m) else {
        return false;
    };
    if t != Vec3::ZERO {
        node.translation = Some(t.to_array());
    }
    if r.xyz().abs().max_element() > 1e-7 {
        node.rotation = Some(UnitQuaternion(r.to_array()));
    }
    if (s - Vec3::ONE).abs().max_element() > 1e-6 {
        node.scale = Some(s.to_array());
    }
    true
}

/// The translation, rotation (unit) and scale of a RenderWare matrix; the rotation is the
/// nearest one for a matrix with shear, the identity when an axis has no length, and a
/// mirroring matrix gets a negative x scale. `None` for non-finite matrices (and for axes too
/// long for an `f32` length).
pub fn decompose(m: &RwMatrix) -> Option<(Vec3, Quat, Vec3)> {
    if ![m.right, m.up, m.at, m.pos].iter().all(|v| v.is_finite()) {
        return None;
    }
    let mut s = Vec3::new(m.right.length(), m.up.length(), m.at.length());
    if m.right.dot(m.up.cross(m.at)) < 0.0 {
        s.x = -s.x;
    }
    let r = if s.abs().min_element() > MIN_AXIS_LENGTH {
        let rot = Mat3::from_cols(m.right / s.x, m.up / s.y, m.at / s.z);
        let q = Quat::from_mat3(&rot);
        if q.is_finite() && q.length_squared() > 0.0 {
            q.normalize()
        } else {
            Quat::IDENTITY
        }
    } else {
        Quat::IDENTITY
    };
    // Finite elements can still overflow a length.
    (s.is_finite() && r.is_finite()).then_some((m.pos, r, s))
}

/// Whether glTF node `a` is `b` or one of its ancestors.
fn is_ancestor_or_self(parents: &[Option<u32>], a: u32, b: u32) -> bool {
    let mut n = Some(b);
    // A tree has no cycles; the bound only guards against a broken parent table.
    for _ in 0..=parents.len() {
        match n {
            Some(x) if x == a => return true,
            Some(x) => n = parents.get(x as usize).copied().flatten(),
            None => return false,
        }
    }
    false
}

/// The geometry's triangles with their material slots: the geometry's triangle array, or the
/// BinMesh's when the array is empty (native geometry or a mesh-only stream). RenderWare's
/// front faces wind counter-clockwise about their normals like glTF's (the corpus' vertex
/// normals agree with the faces' in over 97% of triangles), so the vertex order is kept.
fn geometry_triangles(g: &Geometry) -> Vec<([u32; 3], usize)> {
    let from_array: Vec<([u32; 3], usize)> = g
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.vertices;
            (
                [u32::from(a), u32::from(b), u32::from(c)],
                usize::from(t.material),
            )
        })
        .collect();
    let tris = if from_array.is_empty() {
        g.mesh_header()
            .map(|m| {
                m.triangles()
                    .into_iter()
                    .filter_map(|(v, mat)| Some((v, usize::try_from(mat).ok()?)))
                    .collect()
            })
            .unwrap_or_default()
    } else {
        from_array
    };
    tris
}

/// Unit normals: the given ones normalised; zero or non-finite ones replaced by the
/// normalised sum of the (area-weighted) normals of the triangles using the vertex, or +Z
/// for a vertex on no triangle. Returns the normals and how many were replaced.
fn unit_normals(
    normals: &[rw_core::types::V3d],
    positions: &[[f32; 3]],
    triangles: &[[u32; 3]],
) -> (Vec<[f32; 3]>, usize) {
    let mut out: Vec<Option<Vec3>> = normals
        .iter()
        .map(|n| {
            let l = n.length();
            (l.is_finite() && l > 1e-12).then(|| *n / l)
        })
        .collect();
    let fixed = out.iter().filter(|n| n.is_none()).count();
    if fixed > 0 {
        let mut sums = vec![Vec3::ZERO; positions.len()];
        for t in triangles {
            let p = t.map(|i| Vec3::from_array(positions[i as usize]));
            let f = (p[1] - p[0]).cross(p[2] - p[0]);
            for &i in t {
                sums[i as usize] += f;
            }
        }
        for (n, s) in out.iter_mut().zip(sums) {
            if n.is_none() {
                let l = s.length();
                *n = Some(if l.is_finite() && l > 1e-12 {
                    s / l
                } else {
                    Vec3::Z
                });
            }
        }
    }
    (
        out.into_iter()
            .map(|n| n.unwrap_or(Vec3::Z).to_array())
            .collect(),
        fixed,
    )
}

/// `value` when all finite, else `fallback` (and `bad` set).
fn finite_or<const N: usize>(value: [f32; N], fallback: [f32; N], bad: &mut bool) -> [f32; N] {
    if value.iter().all(|x| x.is_finite()) {
        value
    } else {
        *bad = true;
        fallback
    }
}

/// An 8-bit sRGB colour as linear RGBA (alpha unchanged).
fn linear_rgba(c: &Rgba) -> [f32; 4] {
    let lin = |v: u8| {
        let v = f32::from(v) / 255.0;
        if v <= 0.04045 {
            v / 12.92
        } else {
            ((v + 0.055) / 1.055).powf(2.4)
        }
    };
    [lin(c.r), lin(c.g), lin(c.b), f32::from(c.a) / 255.0]
}

/// `JOINTS_0` and `WEIGHTS_0` of a skin: per vertex the bones of its leading non-zero weights
/// (R-SK-2), a bone named twice merged, bones past `joints` and negative or non-finite
/// weights dropped, the weights normalised to sum 1, unused slots joint 0 with weight 0. A
/// vertex left without a weight gets joint 0 with weight 1. Returns the attributes and the
/// number of such vertices.
pub fn skin_attributes(s: &Skin, joints: usize) -> (Vec<[u8; 4]>, Vec<[f32; 4]>, usize) {
    let mut js = Vec::with_capacity(s.num_vertices());
    let mut ws = Vec::with_capacity(s.num_vertices());
    let mut fixed = 0;
    for (w, &packed) in s.vertex_bone_weights().iter().zip(s.vertex_bone_indices()) {
        let mut slots: Vec<(u8, f64)> = Vec::with_capacity(4);
        for (slot, &weight) in w.to_array().iter().enumerate().take(w.active_count()) {
            let bone = skin::unpack_index(packed, slot as u32);
            if !(weight.is_finite() && weight > 0.0) || usize::from(bone) >= joints {
                continue;
            }
            match slots.iter_mut().find(|(b, _)| *b == bone) {
                Some(e) => e.1 += f64::from(weight),
                None => slots.push((bone, f64::from(weight))),
            }
        }
        let sum: f64 = slots.iter().map(|(_, w)| w).sum();
        if slots.is_empty() || !(sum.is_finite() && sum > 0.0) {
            fixed += 1;
            js.push([0; 4]);
            ws.push([1.0, 0.0, 0.0, 0.0]);
            continue;
        }
        slots.sort_by(|a, b| b.1.total_cmp(&a.1));
        let mut j = [0u8; 4];
        let mut wt = [0f32; 4];
        for (k, (bone, weight)) in slots.iter().enumerate() {
            j[k] = *bone;
            wt[k] = (weight / sum) as f32;
        }
        // Put the rounding residue on the largest weight so the f32 sum is 1.
        let total: f32 = wt.iter().sum();
        wt[0] += 1.0 - total;
        js.push(j);
        ws.push(wt);
    }
    (js, ws, fixed)
}

/// The default file name of an export: the input with the extension `.glb`.
pub fn default_output(input: &Path) -> PathBuf {
    input.with_extension("glb")
}

/// A filter mode's glTF magnification filter (point for the point-sampled modes).
fn mag_filter(mode: u8) -> MagFilter {
    match mode {
        1 | 3 | 4 => MagFilter::Nearest,
        _ => MagFilter::Linear,
    }
}

/// A filter mode's glTF minification filter (`rwFILTERNEAREST` … `rwFILTERLINEARMIPLINEAR`).
fn min_filter(mode: u8) -> MinFilter {
    match mode {
        1 => MinFilter::Nearest,
        3 => MinFilter::NearestMipmapNearest,
        4 => MinFilter::NearestMipmapLinear,
        5 => MinFilter::LinearMipmapNearest,
        6 => MinFilter::LinearMipmapLinear,
        _ => MinFilter::Linear,
    }
}

/// An addressing mode's glTF wrapping mode (border clamps to the edge).
fn wrap(mode: u8) -> WrappingMode {
    match mode {
        2 => WrappingMode::MirroredRepeat,
        3 | 4 => WrappingMode::ClampToEdge,
        _ => WrappingMode::Repeat,
    }
}

/// A mesh's `extras` naming its morph targets, `{"targetNames": […]}` (the convention Blender
/// and three.js read: glTF itself has no target names).
fn target_names(m: &MeshMorph) -> Option<Box<serde_json::value::RawValue>> {
    let names: Vec<&str> = m.targets.iter().map(|t| t.name.as_str()).collect();
    let v = serde_json::json!({ "targetNames": names });
    serde_json::value::RawValue::from_string(v.to_string()).ok()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rw_anim::skin::{pack_indices, MatrixWeights};

    #[test]
    fn decompose_matches_rw_row_vectors() {
        // Rotation 90° about Z, scale 2, translation (1, 2, 3).
        let m = RwMatrix::new(
            Vec3::new(0.0, 2.0, 0.0),
            Vec3::new(-2.0, 0.0, 0.0),
            Vec3::new(0.0, 0.0, 2.0),
            Vec3::new(1.0, 2.0, 3.0),
        );
        let (t, r, s) = decompose(&m).unwrap();
        assert_eq!(t, Vec3::new(1.0, 2.0, 3.0));
        assert!((s - Vec3::splat(2.0)).length() < 1e-6);
        // glTF: p' = T·R·S·p must equal RenderWare's p·M.
        let p = Vec3::new(0.5, -1.0, 2.0);
        let gl = t + r * (s * p);
        assert!((gl - m.transform_point(p)).length() < 1e-5, "{gl}");
        assert!(decompose(&RwMatrix::new(Vec3::NAN, Vec3::Y, Vec3::Z, Vec3::ZERO)).is_none());
        let (_, r0, _) = decompose(&RwMatrix::scaling(Vec3::ZERO)).unwrap();
        assert_eq!(r0, Quat::IDENTITY);
        let huge = Vec3::splat(3e38);
        assert!(decompose(&RwMatrix::new(huge, Vec3::Y, Vec3::Z, Vec3::ZERO)).is_none());
        // A mirror keeps its handedness in the scale.
        let (_, r, s) = decompose(&RwMatrix::scaling(Vec3::new(-1.0, 1.0, 1.0))).unwrap();
        assert!((r * (s * p) - Vec3::new(-0.5, -1.0, 2.0)).length() < 1e-6);
    }

    #[test]
    fn weights_are_normalised_and_merged() {
        let w = [
            MatrixWeights::new([0.5, 0.25, 0.25, 0.0]),
            MatrixWeights::new([0.6, 0.0, 0.4, 0.0]),
            MatrixWeights::new([2.0, 2.0, 0.0, 0.0]),
        ];
        let idx = [
            pack_indices(1, 2, 1, 0),
            pack_indices(3, 0, 0, 0),
            pack_indices(9, 0, 0, 0),
        ];
        let s = Skin::create(3, 10, &w, &idx, &[RwMatrix::IDENTITY; 10]).unwrap();
        let (j, wt, fixed) = skin_attributes(&s, 4);
        assert_eq!(j[0], [1, 2, 0, 0]);
        assert!((wt[0][0] - 0.75).abs() < 1e-6 && (wt[0][1] - 0.25).abs() < 1e-6);
        assert_eq!(j[1], [3, 0, 0, 0]);
        assert_eq!(wt[1], [1.0, 0.0, 0.0, 0.0]);
        // Bone 9 is past the 4 joints: only bone 0 (weight 2) is left.
        assert_eq!(j[2], [0, 0, 0, 0]);
        assert_eq!(wt[2], [1.0, 0.0, 0.0, 0.0]);
        assert_eq!(fixed, 0);
        for w in wt {
            assert_eq!(w.iter().sum::<f32>(), 1.0);
        }
    }

    #[test]
    fn zero_normals_take_their_faces_normal() {
        let pos = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [5.0, 5.0, 5.0],
        ];
        let normals = [Vec3::ZERO, Vec3::new(0.0, 0.0, 3.0), Vec3::NAN, Vec3::ZERO];
        let (n, fixed) = unit_normals(&normals, &pos, &[[0, 1, 2]]);
        assert_eq!(fixed, 3);
        assert_eq!(n, vec![[0.0, 0.0, 1.0]; 4]);
    }

    #[test]
    fn colours_become_linear() {
        assert_eq!(
            linear_rgba(&Rgba::new(255, 0, 255, 128))[..3],
            [1.0, 0.0, 1.0]
        );
        assert!((linear_rgba(&Rgba::new(128, 128, 128, 255))[0] - 0.2158).abs() < 1e-3);
    }
}
