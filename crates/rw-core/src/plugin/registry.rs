//! The per-kind plugin registry (`Rp<Kind>RegisterPlugin`, `Rp<Kind>RegisterPluginStream`,
//! `Rp<Kind>SetStreamAlwaysCallBack`, `Rp<Kind>SetStreamRightsCallBack`) and the Extension
//! reader and writer that dispatch to it (R-PL-1…6, R-ST-8).

use std::fmt;
use std::sync::Arc;

use crate::error::{Error, Result};
use crate::stream::container::ReadCtx;
use crate::stream::ids::{chunk_label, EXTENSION};
use crate::stream::{ChunkRef, Reader, Writer};

use super::{ExtData, ExtEntry, Extension, PluginData};

/// An object that carries an Extension (every kind with stream plugins).
pub trait HasExtension {
    /// The object's plugin data.
    fn extension(&self) -> &Extension;
    /// The object's plugin data, mutable.
    fn extension_mut(&mut self) -> &mut Extension;
}

/// Implements [`HasExtension`] for types whose plugin data is the field `extension`.
#[macro_export]
macro_rules! impl_has_extension {
    ($($t:ty),+ $(,)?) => {$(
        impl $crate::plugin::HasExtension for $t {
            fn extension(&self) -> &$crate::plugin::Extension {
                &self.extension
            }
            fn extension_mut(&mut self) -> &mut $crate::plugin::Extension {
                &mut self.extension
            }
        }
    )+};
}

/// A plugin's stream callbacks for objects of kind `O` (`RwPluginDataChunkReadCallBack`,
/// `…WriteCallBack`, `…GetSizeCallBack`).
pub trait StreamCodec<O>: Send + Sync {
    /// Decodes the chunk payload; `owner` is the object read so far (everything but its
    /// Extension). The codec must consume the whole payload (R-ST-8).
    fn read(
        &self,
        r: &mut Reader<'_>,
        owner: &O,
        ctx: &mut ReadCtx<'_>,
    ) -> Result<Box<dyn PluginData>>;

    /// Encodes `data`; returns `false` to write no chunk at all (RW: size ≤ 0).
    fn write(&self, data: &dyn PluginData, owner: &O, w: &mut Writer) -> Result<bool>;
}

/// Always callback: runs after an object's Extension has been read, chunk present or not.
pub type AlwaysCallback<O> = Arc<dyn Fn(&mut O) + Send + Sync>;
/// Rights callback: runs when the object's right-to-render chunk names the plugin.
pub type RightsCallback<O> = Arc<dyn Fn(&mut O, u32) + Send + Sync>;

/// One registered plugin of one object kind.
pub struct PluginDef<O> {
    /// Plugin ID (= the chunk type of its extension chunk).
    pub id: u32,
    /// Stream codec, if the plugin streams data.
    pub codec: Option<Arc<dyn StreamCodec<O>>>,
    /// Always callback.
    pub always: Option<AlwaysCallback<O>>,
    /// Rights callback.
    pub rights: Option<RightsCallback<O>>,
}

/// The plugins of one object kind, in registration (attach) order.
pub struct KindRegistry<O> {
    plugins: Vec<PluginDef<O>>,
}

impl<O> Default for KindRegistry<O> {
    fn default() -> Self {
        KindRegistry {
            plugins: Vec::new(),
        }
    }
}

impl<O> fmt::Debug for KindRegistry<O> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_list()
            .entries(self.plugins.iter().map(|p| format!("0x{:X}", p.id)))
            .finish()
    }
}

impl<O> KindRegistry<O> {
    /// `Rp<Kind>RegisterPlugin`: registers plugin `id`; a second registration of the same id is
    /// an error (R-PL-1).
    pub fn register(&mut self, id: u32) -> Result<()> {
        if self.plugins.iter().any(|p| p.id == id) {
            return Err(Error::usage(format!(
                "plugin 0x{id:X} is already registered"
            )));
        }
        self.plugins.push(PluginDef {
            id,
            codec: None,
            always: None,
            rights: None,
        });
        Ok(())
    }

    fn def_mut(&mut self, id: u32) -> Result<&mut PluginDef<O>> {
        self.plugins
            .iter_mut()
            .find(|p| p.id == id)
            .ok_or_else(|| Error::usage(format!("plugin 0x{id:X} is not registered")))
    }

    /// `Rp<Kind>RegisterPluginStream`: sets the codec of a registered plugin.
    pub fn register_stream(&mut self, id: u32, codec: Arc<dyn StreamCodec<O>>) -> Result<()> {
        self.def_mut(id)?.codec = Some(codec);
        Ok(())
    }

    /// `Rp<Kind>SetStreamAlwaysCallBack` (e.g. `RpWorldSetStreamAlwaysCallBack`, which runs
    /// after all the world's sectors, and `RpWorldSectorSetStreamAlwaysCallBack`, after each
    /// sector).
    pub fn set_always(&mut self, id: u32, cb: AlwaysCallback<O>) -> Result<()> {
        self.def_mut(id)?.always = Some(cb);
        Ok(())
    }

    /// `Rp<Kind>SetStreamRightsCallBack`.
    pub fn set_rights(&mut self, id: u32, cb: RightsCallback<O>) -> Result<()> {
        self.def_mut(id)?.rights = Some(cb);
        Ok(())
    }

    /// `Rp<Kind>GetPluginOffset`: whether plugin `id` is registered.
    pub fn is_registered(&self, id: u32) -> bool {
        self.plugins.iter().any(|p| p.id == id)
    }

    /// The registered plugin IDs in attach order.
    pub fn ids(&self) -> impl Iterator<Item = u32> + '_ {
        self.plugins.iter().map(|p| p.id)
    }

    fn codec(&self, id: u32) -> Option<&Arc<dyn StreamCodec<O>>> {
        self.plugins
            .iter()
            .find(|p| p.id == id)
            .and_then(|p| p.codec.as_ref())
    }
}

/// Plugin data of the right-to-render chunk (0x1F, L-15): the pipeline a plugin asked for
/// (`RpAtomicSetPipeline`-style `pluginID` and `pluginData`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RightToRender {
    /// Plugin that renders the object (0x116 = skin).
    pub plugin_id: u32,
    /// Plugin-specific data.
    pub extra_data: u32,
}

impl<O: HasExtension> KindRegistry<O> {
    /// Reads an Extension chunk into `owner` (R-ST-8): each plugin chunk goes to its codec or
    /// stays raw; a failing codec leaves the chunk raw with a diagnostic. Then the always
    /// callbacks run in registration order (R-PL-5), then the rights callback named by a
    /// right-to-render chunk (R-PL-6).
    pub fn read_extension(
        &self,
        c: &ChunkRef<'_>,
        owner: &mut O,
        ctx: &mut ReadCtx<'_>,
    ) -> Result<()> {
        if c.missing > 0 {
            return Err(Error::new(
                c.offset,
                crate::ErrorKind::Truncated { needed: c.missing },
            ));
        }
        let mut ext = Extension::new(c.library_id);
        let mut kids = c.children();
        for k in kids.by_ref() {
            let data = match self.codec(k.type_id) {
                Some(codec) => {
                    let mut r = k.reader();
                    let label = chunk_label(k.type_id);
                    match ctx.scope(label, |ctx| codec.read(&mut r, owner, ctx)) {
                        Ok(d) if r.is_empty() => ExtData::Typed(d),
                        Ok(_) => {
                            ctx.invalid(
                                r.offset(),
                                format!(
                                    "{}: {} bytes left unread by the codec; kept raw",
                                    chunk_label(k.type_id),
                                    r.remaining()
                                ),
                            );
                            ExtData::Raw(k.payload.to_vec())
                        }
                        Err(e) => {
                            ctx.invalid(e.offset, format!("{e}; kept raw"));
                            ExtData::Raw(k.payload.to_vec())
                        }
                    }
                }
                None => ExtData::Raw(k.payload.to_vec()),
            };
            ext.entries.push(ExtEntry {
                plugin_id: k.type_id,
                library_id: k.library_id,
                data,
            });
        }
        let tail = kids.tail();
        if !tail.is_empty() {
            ctx.diag(
                kids.offset(),
                format!("{} stray bytes in extension kept as tail", tail.len()),
            );
            ext.tail = tail.to_vec();
        }
        *owner.extension_mut() = ext;
        for p in &self.plugins {
            if let Some(cb) = &p.always {
                cb(owner);
            }
        }
        if let Some(rtr) = owner.extension().get::<RightToRender>().copied() {
            if let Some(cb) = self
                .plugins
                .iter()
                .find(|p| p.id == rtr.plugin_id)
                .and_then(|p| p.rights.as_ref())
            {
                cb(owner, rtr.extra_data);
            }
        }
        Ok(())
    }

    /// Writes `owner`'s Extension chunk (R-PL-4): entries in stored order, typed ones
    /// re-encoded by their codec (omitted when it writes no chunk), raw ones verbatim.
    pub fn write_extension(&self, owner: &O, w: &mut Writer) -> Result<()> {
        let ext = owner.extension();
        let m = w.begin(EXTENSION, ext.library_id);
        for e in &ext.entries {
            match &e.data {
                ExtData::Raw(b) => w.leaf(e.plugin_id, e.library_id, b),
                ExtData::Typed(d) => {
                    let codec = self.codec(e.plugin_id).ok_or_else(|| {
                        Error::usage(format!(
                            "no stream codec registered for plugin 0x{:X}",
                            e.plugin_id
                        ))
                    })?;
                    let start = w.len();
                    let cm = w.begin(e.plugin_id, e.library_id);
                    if codec.write(d.as_ref(), owner, w)? {
                        w.end(cm);
                    } else {
                        w.truncate(start);
                    }
                }
            }
        }
        w.bytes(&ext.tail);
        w.end(m);
        Ok(())
    }
}

/// The codec of the right-to-render chunk (0x1F).
pub struct RightToRenderCodec;

impl<O> StreamCodec<O> for RightToRenderCodec {
    fn read(
        &self,
        r: &mut Reader<'_>,
        _owner: &O,
        _ctx: &mut ReadCtx<'_>,
    ) -> Result<Box<dyn PluginData>> {
        let plugin_id = r.u32()?;
        let extra_data = r.u32()?;
        Ok(Box::new(RightToRender {
            plugin_id,
            extra_data,
        }))
    }

    fn write(&self, data: &dyn PluginData, _owner: &O, w: &mut Writer) -> Result<bool> {
        let d = downcast::<RightToRender>(data)?;
        if d.plugin_id == 0 {
            return Ok(false);
        }
        w.u32(d.plugin_id);
        w.u32(d.extra_data);
        Ok(true)
    }
}

/// Downcasts plugin data handed to a codec to the codec's own type.
pub fn downcast<T: PluginData>(data: &dyn PluginData) -> Result<&T> {
    data.as_any()
        .downcast_ref::<T>()
        .ok_or_else(|| Error::usage("plugin data of the wrong type for its codec"))
}
