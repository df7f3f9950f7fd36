//! The engine (User Guide Volume I, §3.2, ch. 4): its lifecycle (`RwEngineInit`,
//! `RwEngineOpen`, `RwEngineStart`, `RwEngineStop`, `RwEngineClose`, `RwEngineTerm`) and the
//! plugin registries it owns, one per object kind. Several engines may coexist: there is no
//! global state.

use std::any::Any;
use std::sync::Arc;

use crate::atomic::Atomic;
use crate::camera::Camera;
use crate::clump::Clump;
use crate::error::{Error, Result};
use crate::frame::FrameRecord;
use crate::geometry::Geometry;
use crate::light::Light;
use crate::material::Material;
use crate::mesh::BinMeshCodec;
use crate::plugin::registry::{KindRegistry, RightToRenderCodec};
use crate::stream::ids::{BIN_MESH, RIGHT_TO_RENDER};
use crate::texture::Texture;
use crate::txd::{NativeTextureChunk, TexDictionary};
use crate::world::{World, WorldSector};

/// Where the engine is in its lifecycle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum EngineState {
    /// After `RwEngineInit`: plugins may attach.
    Initialized,
    /// After `RwEngineOpen`: plugins may still attach.
    Opened,
    /// After `RwEngineStart`: running; no more plugins.
    Started,
}

/// The RenderWare engine: plugin registries per object kind, global plugin data, state.
/// The registries are read through `Deref` (`engine.geometry`); they can be changed only
/// through [`Engine::plugins_mut`], before the engine is started (R-PL-1).
pub struct Engine {
    state: EngineState,
    globals: Vec<(u32, Box<dyn Any + Send + Sync>)>,
    registries: Registries,
}

/// The plugin registries of an engine, one per object kind with stream plugins.
#[derive(Default)]
pub struct Registries {
    /// Frame plugins (`RwFrameRegisterPlugin…`).
    pub frame: KindRegistry<FrameRecord>,
    /// Geometry plugins (`RpGeometryRegisterPlugin…`).
    pub geometry: KindRegistry<Geometry>,
    /// Material plugins (`RpMaterialRegisterPlugin…`).
    pub material: KindRegistry<Material>,
    /// Texture plugins (`RwTextureRegisterPlugin…`) for texture chunks in materials.
    pub texture: KindRegistry<Texture>,
    /// Texture plugins (`RwTextureRegisterPlugin…`) for native textures in dictionaries.
    pub texture_native: KindRegistry<NativeTextureChunk>,
    /// Texture dictionary plugins (`RwTexDictionaryRegisterPlugin…`).
    pub tex_dictionary: KindRegistry<TexDictionary>,
    /// Atomic plugins (`RpAtomicRegisterPlugin…`).
    pub atomic: KindRegistry<Atomic>,
    /// Clump plugins (`RpClumpRegisterPlugin…`).
    pub clump: KindRegistry<Clump>,
    /// Light plugins (`RpLightRegisterPlugin…`).
    pub light: KindRegistry<Light>,
    /// Camera plugins (`RwCameraRegisterPlugin…`).
    pub camera: KindRegistry<Camera>,
    /// World plugins (`RpWorldRegisterPlugin…`).
    pub world: KindRegistry<World>,
    /// World sector plugins (`RpWorldSectorRegisterPlugin…`).
    pub world_sector: KindRegistry<WorldSector>,
}

impl std::ops::Deref for Engine {
    type Target = Registries;
    fn deref(&self) -> &Registries {
        &self.registries
    }
}

impl std::fmt::Debug for Engine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Engine")
            .field("state", &self.state)
            .field("geometry", &self.geometry)
            .field("atomic", &self.atomic)
            .finish_non_exhaustive()
    }
}

impl Default for Engine {
    /// An initialised engine with the core's own plugins attached.
    fn default() -> Self {
        Engine::init()
    }
}

impl Engine {
    /// `RwEngineInit`: an engine with the core's plugins attached — BinMesh (0x50E) on
    /// geometries and world sectors, right-to-render (0x1F) on atomics, materials, worlds,
    /// world sectors and cameras.
    pub fn init() -> Engine {
        let mut registries = Registries::default();
        registries
            .attach_core()
            .expect("core plugins attach to a new engine");
        Engine {
            state: EngineState::Initialized,
            globals: Vec::new(),
            registries,
        }
    }
}

impl Registries {
    fn attach_core(&mut self) -> Result<()> {
        self.geometry.register(BIN_MESH)?;
        self.geometry
            .register_stream(BIN_MESH, Arc::new(BinMeshCodec))?;
        self.world_sector.register(BIN_MESH)?;
        self.world_sector
            .register_stream(BIN_MESH, Arc::new(BinMeshCodec))?;
        self.atomic.register(RIGHT_TO_RENDER)?;
        self.atomic
            .register_stream(RIGHT_TO_RENDER, Arc::new(RightToRenderCodec))?;
        self.material.register(RIGHT_TO_RENDER)?;
        self.material
            .register_stream(RIGHT_TO_RENDER, Arc::new(RightToRenderCodec))?;
        self.world.register(RIGHT_TO_RENDER)?;
        self.world
            .register_stream(RIGHT_TO_RENDER, Arc::new(RightToRenderCodec))?;
        self.world_sector.register(RIGHT_TO_RENDER)?;
        self.world_sector
            .register_stream(RIGHT_TO_RENDER, Arc::new(RightToRenderCodec))?;
        self.camera.register(RIGHT_TO_RENDER)?;
        self.camera
            .register_stream(RIGHT_TO_RENDER, Arc::new(RightToRenderCodec))?;
        Ok(())
    }
}

impl Engine {
    /// The lifecycle state.
    pub fn state(&self) -> EngineState {
        self.state
    }

    /// `RwEngineOpen`.
    pub fn open(&mut self) -> Result<()> {
        if self.state != EngineState::Initialized {
            return Err(Error::usage(
                "RwEngineOpen: the engine is not just initialised",
            ));
        }
        self.state = EngineState::Opened;
        Ok(())
    }

    /// `RwEngineStart`: after this no plugin may attach.
    pub fn start(&mut self) -> Result<()> {
        if self.state == EngineState::Started {
            return Err(Error::usage("RwEngineStart: the engine is already started"));
        }
        self.state = EngineState::Started;
        Ok(())
    }

    /// `RwEngineStop`: back to the opened state.
    pub fn stop(&mut self) -> Result<()> {
        if self.state != EngineState::Started {
            return Err(Error::usage("RwEngineStop: the engine is not started"));
        }
        self.state = EngineState::Opened;
        Ok(())
    }

    /// Mutable access to the registries for attaching plugins (`RpXxxPluginAttach`): an
    /// error once the engine is started (R-PL-1).
    pub fn plugins_mut(&mut self) -> Result<&mut Registries> {
        self.check_not_started()?;
        Ok(&mut self.registries)
    }

    fn check_not_started(&self) -> Result<()> {
        if self.state == EngineState::Started {
            return Err(Error::usage(
                "plugins must attach before RwEngineStart (the engine is started)",
            ));
        }
        Ok(())
    }

    /// `RwEngineRegisterPlugin`: global plugin data under `id`; a duplicate id or a started
    /// engine is an error.
    pub fn register_global<T: Any + Send + Sync>(&mut self, id: u32, data: T) -> Result<()> {
        self.check_not_started()?;
        if self.globals.iter().any(|(i, _)| *i == id) {
            return Err(Error::usage(format!(
                "engine plugin 0x{id:X} is already registered"
            )));
        }
        self.globals.push((id, Box::new(data)));
        Ok(())
    }

    /// `RwEngineGetPluginOffset`: the global data of plugin `id`, if registered.
    pub fn global<T: Any>(&self, id: u32) -> Option<&T> {
        self.globals
            .iter()
            .find(|(i, _)| *i == id)
            .and_then(|(_, d)| d.downcast_ref::<T>())
    }

    /// `RwEngineGetVersion`: the library version rwkit writes by default (3.7.0.2).
    pub fn version(&self) -> u32 {
        0x37002
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// R-PL-1: plugins attach before `RwEngineStart`, once per kind; global plugin data is
    /// found by ID (`RwEngineGetPluginOffset`) and absent IDs report none.
    #[test]
    fn r_pl_1_registration_rules() {
        let mut e = Engine::init();
        assert_eq!(e.state(), EngineState::Initialized);
        e.plugins_mut().unwrap().atomic.register(0x120).unwrap();
        assert!(
            e.plugins_mut().unwrap().atomic.register(0x120).is_err(),
            "duplicate"
        );
        assert!(e.geometry.is_registered(0x50E), "core BinMesh codec");
        e.register_global(0x120, 7u32).unwrap();
        assert!(e.register_global(0x120, 8u32).is_err());
        assert_eq!(e.global::<u32>(0x120), Some(&7));
        assert_eq!(e.global::<u32>(0x12E), None);
        e.open().unwrap();
        e.plugins_mut().unwrap().clump.register(0x11F).unwrap();
        e.start().unwrap();
        assert!(e.plugins_mut().is_err(), "no plugins after RwEngineStart");
        assert!(e.register_global(0x130, 1u8).is_err());
        e.stop().unwrap();
        assert_eq!(e.state(), EngineState::Opened);
        assert_eq!(e.version(), 0x37002);
    }
}
