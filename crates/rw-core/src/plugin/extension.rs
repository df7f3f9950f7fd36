//! Per-object plugin data: the contents of an Extension chunk (0x03), typed where a plugin's
//! codec claimed the chunk and raw where nobody did, in file order (R-PL-3, R-PL-4).

use std::any::Any;
use std::fmt::Debug;

use crate::stream::LibraryId;

/// Typed data of one plugin attached to one object (what `Rp<Kind>RegisterPlugin` reserves in
/// the object, decoded by the plugin's `RegisterPluginStream` read callback).
///
/// RenderWare's constructor, destructor and copy callbacks are Rust's construction, `Drop`
/// and [`PluginData::clone_box`].
pub trait PluginData: Any + Debug + Send + Sync {
    /// Copy callback: a deep copy of this data (used when the owning object is cloned).
    fn clone_box(&self) -> Box<dyn PluginData>;
    /// Upcast for downcasting to the concrete type.
    fn as_any(&self) -> &dyn Any;
    /// Mutable upcast for downcasting to the concrete type.
    fn as_any_mut(&mut self) -> &mut dyn Any;
}

impl<T: Any + Debug + Clone + Send + Sync> PluginData for T {
    fn clone_box(&self) -> Box<dyn PluginData> {
        Box::new(self.clone())
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}

impl Clone for Box<dyn PluginData> {
    fn clone(&self) -> Self {
        (**self).clone_box()
    }
}

/// The payload of one plugin chunk.
#[derive(Debug, Clone)]
pub enum ExtData {
    /// Exact bytes of a chunk no codec claimed (or whose codec failed: fail-soft, R-ST-8).
    Raw(Vec<u8>),
    /// Data decoded by the plugin's codec; re-encoded on write.
    Typed(Box<dyn PluginData>),
}

/// One plugin chunk inside an Extension.
#[derive(Debug, Clone)]
pub struct ExtEntry {
    /// The chunk type = plugin ID (`MAKECHUNKID(vendor, id)`).
    pub plugin_id: u32,
    /// The chunk's stamp, written back unchanged.
    pub library_id: LibraryId,
    /// Typed or raw payload.
    pub data: ExtData,
}

/// The Extension chunk of an object: its plugin chunks in file order.
#[derive(Debug, Clone, Default)]
pub struct Extension {
    /// The Extension chunk's own stamp.
    pub library_id: LibraryId,
    /// Plugin chunks, in file order.
    pub entries: Vec<ExtEntry>,
    /// Bytes after the last whole plugin chunk (never seen in real files; kept verbatim).
    pub tail: Vec<u8>,
}

impl Extension {
    /// An empty extension with the given stamp.
    pub fn new(library_id: LibraryId) -> Self {
        Extension {
            library_id,
            entries: Vec::new(),
            tail: Vec::new(),
        }
    }

    /// The entry for `plugin_id`, if present.
    pub fn entry(&self, plugin_id: u32) -> Option<&ExtEntry> {
        self.entries.iter().find(|e| e.plugin_id == plugin_id)
    }

    /// Typed data of type `T`, if a codec decoded some.
    pub fn get<T: PluginData>(&self) -> Option<&T> {
        // `(**d)`: the boxed value itself. `d.as_any()` would pick the blanket impl for
        // `Box<dyn PluginData>` (a Box is `PluginData` too) and never downcast.
        self.entries.iter().find_map(|e| match &e.data {
            ExtData::Typed(d) => (**d).as_any().downcast_ref::<T>(),
            ExtData::Raw(_) => None,
        })
    }

    /// Mutable typed data of type `T`.
    pub fn get_mut<T: PluginData>(&mut self) -> Option<&mut T> {
        self.entries.iter_mut().find_map(|e| match &mut e.data {
            ExtData::Typed(d) => (**d).as_any_mut().downcast_mut::<T>(),
            ExtData::Raw(_) => None,
        })
    }

    /// Raw bytes of the chunk `plugin_id`, if it is present and not decoded.
    pub fn raw(&self, plugin_id: u32) -> Option<&[u8]> {
        self.entries
            .iter()
            .find(|e| e.plugin_id == plugin_id)
            .and_then(|e| match &e.data {
                ExtData::Raw(b) => Some(b.as_slice()),
                ExtData::Typed(_) => None,
            })
    }

    /// Sets the typed data of `plugin_id`: replaces the existing entry in place, or appends a
    /// new one (after the stored entries, R-PL-4) with the extension's stamp.
    pub fn set(&mut self, plugin_id: u32, data: Box<dyn PluginData>) {
        if let Some(e) = self.entries.iter_mut().find(|e| e.plugin_id == plugin_id) {
            e.data = ExtData::Typed(data);
        } else {
            self.entries.push(ExtEntry {
                plugin_id,
                library_id: self.library_id,
                data: ExtData::Typed(data),
            });
        }
    }

    /// Removes every entry of `plugin_id`; returns whether any was present.
    pub fn remove(&mut self, plugin_id: u32) -> bool {
        let before = self.entries.len();
        self.entries.retain(|e| e.plugin_id != plugin_id);
        before != self.entries.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Clone, PartialEq)]
    struct Data(u32);

    /// Typed entries downcast to their own type (not to the `Box` around them).
    #[test]
    fn typed_entries_downcast() {
        let mut ext = Extension::new(LibraryId::DEFAULT);
        ext.set(0x11F, Box::new(Data(7)));
        assert_eq!(ext.get::<Data>(), Some(&Data(7)));
        ext.get_mut::<Data>().unwrap().0 = 8;
        assert_eq!(ext.get::<Data>(), Some(&Data(8)));
        assert!(ext.get::<u32>().is_none());
    }
}
