//! Animated atomics on the CPU (ARCHITECTURE "CPU produces, GPU draws"): a clump whose HAnim
//! hierarchy is posed by an animation (`RpHAnimHierarchyAddAnimTime`,
//! `RpHAnimHierarchyUpdateMatrices`) and whose skinned atomics are skinned by rw-anim's
//! `SkinningJob` (`RpSkin`'s generic pipeline); whose morphing atomics play their geometry's
//! interpolators (`RpMorphAtomicAddTime`, the morph instance step); and whose delta-morph
//! atomics play a DMorph animation (`RpDMorphAtomicAddTime`, the DMorph render callback's
//! vertex update). The renderer only uploads the results.

use std::sync::Arc;

use rw_anim::anim::PlayableAnimation;
use rw_anim::dmorph::{self, DMorphAnimation};
use rw_anim::hanim::{self, HierarchyAnim};
use rw_anim::morph;
use rw_anim::skin::{self, SkinnedVertices};
use rw_anim::stdkey::HAnimInterpFrame;
use rw_core::clump::Clump;
use rw_core::frame::FrameId;
use rw_core::types::RwMatrix;

use crate::error::{RenderError, Result};
use crate::scene::{Scene, TextureSource};

fn err(e: rw_core::Error) -> RenderError {
    RenderError::Scene(e.to_string())
}

/// How an atomic's vertices move.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Deform {
    /// Drawn as its geometry's first morph target.
    Rigid,
    /// `RpSkin`: skinned by the clump's hierarchy.
    Skin,
    /// `RpMorph`: its geometry has interpolators; drawn between two morph targets.
    Morph,
    /// `RpDMorph`: its geometry has delta targets; drawn with the atomic's values applied.
    DMorph,
}

/// A clump with its hierarchy (if any), an optional animation playing on it, the skinned or
/// morphed vertices of its deforming atomics and their delta-morph state.
pub struct AnimatedClump {
    /// The clump (frames posed by the animation).
    pub clump: Clump,
    hierarchy: Option<FrameId>,
    play: Option<HierarchyAnim>,
    deform: Vec<Deform>,
    /// Skinned or morphed vertices (empty until [`update`](Self::update)).
    vertices: Vec<SkinnedVertices>,
    dmorph_anim: Option<Arc<DMorphAnimation>>,
}

impl AnimatedClump {
    /// `RpHAnimFrameGetHierarchy` + `RpHAnimHierarchyAttach` + `RpSkinAtomicSetHAnimHierarchy`
    /// for every skinned atomic; `RpDMorphAtomicInitialize` for every atomic whose geometry
    /// has delta targets. A clump without a hierarchy, skin or morph is drawn as it is.
    /// Skin wins over morphing on one atomic (RpSkin skins the first morph target).
    pub fn new(mut clump: Clump) -> Result<AnimatedClump> {
        let hierarchy = hanim::clump_find_hierarchy(&clump);
        if let Some(hf) = hierarchy {
            hanim::with_frame_hierarchy(&mut clump.frames, hf, |h, f| h.attach(f)).map_err(err)?;
        }
        let mut deform = vec![Deform::Rigid; clump.atomics.len()];
        for (i, d) in deform.iter_mut().enumerate() {
            let Some(g) = clump.atomic_geometry(i) else {
                continue;
            };
            *d = if hierarchy.is_some() && skin::geometry_get_skin(g).is_some() {
                Deform::Skin
            } else if g.morph_targets.len() >= 2 && morph::geometry_get_num_interpolators(g) > 0 {
                Deform::Morph
            } else if dmorph::geometry_get_num_dmorph_targets(g) > 0 {
                Deform::DMorph
            } else {
                Deform::Rigid
            };
            match *d {
                Deform::Skin => skin::atomic_set_hierarchy(&mut clump.atomics[i], hierarchy),
                Deform::DMorph => dmorph::atomic_initialize(&mut clump.atomics[i]),
                _ => {}
            }
        }
        Ok(AnimatedClump {
            vertices: vec![SkinnedVertices::default(); clump.atomics.len()],
            clump,
            hierarchy,
            play: None,
            deform,
            dmorph_anim: None,
        })
    }

    /// How atomic `i` deforms (`None` past the clump's atomics).
    pub fn deform(&self, i: usize) -> Option<Deform> {
        self.deform.get(i).copied()
    }

    /// `RpDMorphAtomicSetAnimation` on every delta-morph atomic. Errors when the clump has none.
    pub fn set_dmorph_animation(&mut self, anim: Arc<DMorphAnimation>) -> Result<()> {
        if !self.deform.contains(&Deform::DMorph) {
            return Err(RenderError::Scene(
                "the clump has no atomic with DMorph delta targets".into(),
            ));
        }
        self.dmorph_anim = Some(anim);
        self.restart_dmorph()
    }

    /// Restarts the DMorph animation (at time 0) on every delta-morph atomic.
    fn restart_dmorph(&mut self) -> Result<()> {
        let Some(anim) = &self.dmorph_anim else {
            return Ok(());
        };
        for i in self.indices(Deform::DMorph) {
            let Some(g) = self.clump.atomic_geometry(i).cloned() else {
                continue;
            };
            dmorph::atomic_set_animation(&mut self.clump.atomics[i], &g, Some(Arc::clone(anim)))
                .map_err(err)?;
        }
        Ok(())
    }

    /// Whether any atomic morphs or delta-morphs.
    fn morphs(&self) -> bool {
        self.deform
            .iter()
            .any(|d| matches!(d, Deform::Morph | Deform::DMorph))
    }

    fn indices(&self, kind: Deform) -> Vec<usize> {
        (0..self.deform.len())
            .filter(|&i| self.deform[i] == kind)
            .collect()
    }

    /// `RpMorphAtomicAddTime` on every morphing atomic and `RpDMorphAtomicAddTime` on every
    /// delta-morph atomic with an animation (`dt` finite and ≥ 0).
    fn add_morph_time(&mut self, dt: f32) -> Result<()> {
        if !(dt.is_finite() && dt >= 0.0) {
            return Err(RenderError::Scene(format!(
                "morph time {dt}: not a finite number of seconds ≥ 0"
            )));
        }
        for i in self.indices(Deform::Morph) {
            morph::clump_atomic_add_time(&mut self.clump, i, dt).map_err(err)?;
        }
        if self.dmorph_anim.is_some() {
            for i in self.indices(Deform::DMorph) {
                dmorph::atomic_add_time(&mut self.clump.atomics[i], dt).map_err(err)?;
            }
        }
        Ok(())
    }

    /// Whether the clump has a hierarchy.
    pub fn has_hierarchy(&self) -> bool {
        self.hierarchy.is_some()
    }

    /// `RpHAnimHierarchySetCurrentAnim`: errors without a hierarchy or when the animation
    /// does not fit it.
    pub fn set_animation(
        &mut self,
        anim: Arc<dyn PlayableAnimation<HAnimInterpFrame>>,
    ) -> Result<()> {
        let hf = self
            .hierarchy
            .ok_or_else(|| RenderError::Scene("the clump has no HAnim hierarchy".into()))?;
        let mut play =
            hanim::with_frame_hierarchy(&mut self.clump.frames, hf, |h, _| HierarchyAnim::new(h))
                .map_err(err)?;
        play.set_current_anim(anim).map_err(err)?;
        self.play = Some(play);
        Ok(())
    }

    /// `RpHAnimHierarchySetCurrentAnimTime`; morphing atomics restart at interpolator 0
    /// (`RpMorphAtomicSetCurrentInterpolator(0)` + `RpMorphAtomicSetTime(0)`) and delta-morph
    /// animations at time 0, then both play `t` seconds (`t` ≥ 0 when the clump morphs).
    pub fn set_time(&mut self, t: f32) -> Result<()> {
        if let Some(p) = &mut self.play {
            p.set_current_anim_time(t).map_err(err)?;
        }
        if self.morphs() {
            for i in self.indices(Deform::Morph) {
                morph::clump_atomic_set_current_interpolator(&mut self.clump, i, 0).map_err(err)?;
                morph::clump_atomic_set_time(&mut self.clump, i, 0.0).map_err(err)?;
            }
            self.restart_dmorph()?;
            self.add_morph_time(t)?;
        }
        Ok(())
    }

    /// `RpHAnimHierarchyAddAnimTime`, `RpMorphAtomicAddTime` and `RpDMorphAtomicAddTime`.
    pub fn add_time(&mut self, dt: f32) -> Result<()> {
        if let Some(p) = &mut self.play {
            p.add_anim_time(dt).map_err(err)?;
        }
        if self.morphs() {
            self.add_morph_time(dt)?;
        }
        Ok(())
    }

    /// `RpHAnimHierarchyUpdateMatrices` (the animation's pose, or the frames' own matrices
    /// without an animation), then the CPU skin pipeline for every skinned atomic, the
    /// interpolated morph targets of every morphing atomic and the delta targets of every
    /// delta-morph atomic (applied to its geometry in place, RenderWare's way).
    pub fn update(&mut self) -> Result<()> {
        self.update_hierarchy()?;
        for i in 0..self.deform.len() {
            match self.deform[i] {
                Deform::Skin => {
                    skin::clump_skin_atomic_into(&mut self.clump, i, &mut self.vertices[i])
                        .map_err(err)?;
                }
                Deform::Morph => {
                    let (Some(g), Some(a)) =
                        (self.clump.atomic_geometry(i), self.clump.atomics.get(i))
                    else {
                        continue;
                    };
                    let m = morph::interpolated_vertices(g, &a.interpolator).map_err(err)?;
                    self.vertices[i] = SkinnedVertices {
                        positions: m.positions,
                        normals: m.normals,
                    };
                }
                Deform::DMorph => {
                    dmorph::clump_atomic_build(&mut self.clump, i).map_err(err)?;
                }
                Deform::Rigid => {}
            }
        }
        Ok(())
    }

    fn update_hierarchy(&mut self) -> Result<()> {
        let Some(hf) = self.hierarchy else {
            return Ok(());
        };
        let play = &mut self.play;
        hanim::with_frame_hierarchy(&mut self.clump.frames, hf, |h, f| match play {
            Some(p) => p.update_matrices(h, f),
            None => {
                let locals = h
                    .nodes()
                    .iter()
                    .map(|n| {
                        n.frame
                            .and_then(|id| f.matrix(id).ok().copied())
                            .unwrap_or(RwMatrix::IDENTITY)
                    })
                    .collect::<Vec<_>>();
                h.update_matrices(f, &locals)
            }
        })
        .map_err(err)
    }

    /// Adds the clump to a scene ([`Scene::add_clump_with`]) with the skinned and morphed
    /// vertices.
    pub fn add_to_scene(
        &mut self,
        scene: &mut Scene,
        textures: &mut TextureSource,
        in_world: bool,
    ) {
        let sk: Vec<Option<(&[glam::Vec3], &[glam::Vec3])>> = self
            .vertices
            .iter()
            .map(|v| (!v.positions.is_empty()).then_some((&v.positions[..], &v.normals[..])))
            .collect();
        scene.add_clump_with(&mut self.clump, textures, in_world, &sk);
    }

    /// Refreshes the atomics [`add_to_scene`](Self::add_to_scene) put into `scene` at
    /// `first..` after an [`update`](Self::update): skinned and morphed positions and normals,
    /// delta-morphed positions, normals, prelight and UVs, and the frames' LTMs, keeping meshes
    /// and materials (the per-frame upload path).
    pub fn refresh_scene(&mut self, scene: &mut Scene, first: usize) -> Result<()> {
        let n = self.clump.atomics.len();
        self.clump.sync_dirty();
        for k in 0..n {
            let i = n - 1 - k;
            let Some(d) = scene.atomics.get_mut(first + k) else {
                return Err(RenderError::Scene(format!(
                    "refresh_scene: the scene has no atomic {}",
                    first + k
                )));
            };
            if let Ok(f) = u32::try_from(self.clump.atomics[i].frame) {
                if let Ok(ltm) = self.clump.frames.get_ltm(FrameId(f)) {
                    d.ltm = ltm;
                }
            }
            let v = &self.vertices[i];
            if !v.positions.is_empty() {
                copy_same(&mut d.geometry.positions, &v.positions);
                if let Some(nrm) = d.geometry.normals.as_mut() {
                    copy_same(nrm, &v.normals);
                }
            }
            if self.deform[i] == Deform::DMorph {
                if let Some(g) = self.clump.atomic_geometry(i) {
                    refresh_dmorph(&mut d.geometry, g);
                }
            }
        }
        Ok(())
    }
}

/// Copies `src` over `dst` when their lengths agree.
fn copy_same<T: Copy>(dst: &mut [T], src: &[T]) {
    if dst.len() == src.len() {
        dst.copy_from_slice(src);
    }
}

/// The vertex arrays a delta-morphed geometry changed in place: its first morph target's
/// positions and normals, prelight colours and first UV set.
fn refresh_dmorph(d: &mut crate::scene::DrawGeometry, g: &rw_core::geometry::Geometry) {
    if let Some(t) = g.morph_targets.first() {
        copy_same(&mut d.positions, &t.vertices);
        if let Some(n) = d.normals.as_mut() {
            copy_same(n, &t.normals);
        }
    }
    if let (Some(dst), Some(src)) = (d.prelit.as_mut(), g.prelit.as_ref()) {
        copy_same(dst, src);
    }
    if let (Some(dst), Some(src)) = (d.uvs.as_mut(), g.tex_coords.first()) {
        if dst.len() == src.len() {
            for (a, b) in dst.iter_mut().zip(src) {
                *a = glam::Vec2::new(b.u, b.v);
            }
        }
    }
}
