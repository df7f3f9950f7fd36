//! Skinned, animated atomics (RpSkin + RpHAnim on the CPU, spec ARCHITECTURE "CPU produces,
//! GPU draws"): a clump whose HAnim hierarchy is posed by an animation
//! (`RpHAnimHierarchyAddAnimTime`, `RpHAnimHierarchyUpdateMatrices`) and whose skinned atomics
//! are skinned by rw-anim's `SkinningJob` (`RpSkin`'s generic pipeline); the renderer only
//! uploads the results.

use std::sync::Arc;

use rw_anim::anim::PlayableAnimation;
use rw_anim::hanim::{self, HierarchyAnim};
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

/// A clump with its hierarchy (if any), an optional animation playing on it and the skinned
/// vertices of its skinned atomics.
pub struct AnimatedClump {
    /// The clump (frames posed by the animation).
    pub clump: Clump,
    hierarchy: Option<FrameId>,
    play: Option<HierarchyAnim>,
    skinned: Vec<Option<SkinnedVertices>>,
}

impl AnimatedClump {
    /// `RpHAnimFrameGetHierarchy` + `RpHAnimHierarchyAttach` + `RpSkinAtomicSetHAnimHierarchy`
    /// for every skinned atomic. A clump without a hierarchy or skin is drawn as it is.
    pub fn new(mut clump: Clump) -> Result<AnimatedClump> {
        let hierarchy = hanim::clump_find_hierarchy(&clump);
        let mut skinned = vec![None; clump.atomics.len()];
        if let Some(hf) = hierarchy {
            hanim::with_frame_hierarchy(&mut clump.frames, hf, |h, f| h.attach(f)).map_err(err)?;
            for (i, s) in skinned.iter_mut().enumerate() {
                let has_skin = clump
                    .atomic_geometry(i)
                    .is_some_and(|g| skin::geometry_get_skin(g).is_some());
                if has_skin {
                    skin::atomic_set_hierarchy(&mut clump.atomics[i], Some(hf));
                    *s = Some(SkinnedVertices::default());
                }
            }
        }
        Ok(AnimatedClump {
            clump,
            hierarchy,
            play: None,
            skinned,
        })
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

    /// `RpHAnimHierarchySetCurrentAnimTime`.
    pub fn set_time(&mut self, t: f32) -> Result<()> {
        match &mut self.play {
            Some(p) => p.set_current_anim_time(t).map_err(err),
            None => Ok(()),
        }
    }

    /// `RpHAnimHierarchyAddAnimTime`.
    pub fn add_time(&mut self, dt: f32) -> Result<()> {
        match &mut self.play {
            Some(p) => p.add_anim_time(dt).map_err(err),
            None => Ok(()),
        }
    }

    /// `RpHAnimHierarchyUpdateMatrices` (the animation's pose, or the frames' own matrices
    /// without an animation), then the CPU skin pipeline for every skinned atomic.
    pub fn update(&mut self) -> Result<()> {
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
        .map_err(err)?;
        for i in 0..self.skinned.len() {
            if let Some(out) = self.skinned[i].as_mut() {
                skin::clump_skin_atomic_into(&mut self.clump, i, out).map_err(err)?;
            }
        }
        Ok(())
    }

    /// Adds the clump to a scene ([`Scene::add_clump_with`]) with the skinned vertices.
    pub fn add_to_scene(
        &mut self,
        scene: &mut Scene,
        textures: &mut TextureSource,
        in_world: bool,
    ) {
        let sk: Vec<Option<(&[glam::Vec3], &[glam::Vec3])>> = self
            .skinned
            .iter()
            .map(|s| {
                s.as_ref()
                    .filter(|v| !v.positions.is_empty())
                    .map(|v| (&v.positions[..], &v.normals[..]))
            })
            .collect();
        scene.add_clump_with(&mut self.clump, textures, in_world, &sk);
    }

    /// Refreshes the atomics [`add_to_scene`](Self::add_to_scene) put into `scene` at
    /// `first..` after an [`update`](Self::update): skinned positions and normals and the
    /// frames' LTMs, keeping meshes and materials (the per-frame upload path).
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
            if let Some(v) = &self.skinned[i] {
                if d.geometry.positions.len() == v.positions.len() {
                    d.geometry.positions.copy_from_slice(&v.positions);
                }
                if let Some(nrm) = d.geometry.normals.as_mut() {
                    if nrm.len() == v.normals.len() {
                        nrm.copy_from_slice(&v.normals);
                    }
                }
            }
        }
        Ok(())
    }
}
