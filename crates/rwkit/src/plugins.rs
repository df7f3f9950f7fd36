//! The engine every `rwkit` command reads with: the core plus every plugin rwkit implements,
//! attached in RenderWare's order (`RpWorldPluginAttach` … `RpUVAnimPluginAttach`), so each
//! plugin chunk a file carries is decoded, checked and written back from its typed data.

use rw_anim::{dmorph, hanim, morph, skin};
use rw_core::Engine;
use rw_fx::{matfx, uvanim};
use rw_world::collision;

/// `RwEngineInit`, every plugin's `PluginAttach`, `RwEngineOpen`, `RwEngineStart`.
pub fn engine() -> Result<Engine, String> {
    let mut e = Engine::init();
    let attach: [fn(&mut Engine) -> rw_core::error::Result<()>; 7] = [
        hanim::attach,
        skin::attach,
        morph::attach,
        dmorph::attach,
        matfx::attach,
        uvanim::attach,
        collision::attach,
    ];
    for a in attach {
        a(&mut e).map_err(|e| e.to_string())?;
    }
    e.open().map_err(|e| e.to_string())?;
    e.start().map_err(|e| e.to_string())?;
    Ok(e)
}
