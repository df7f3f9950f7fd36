//! A whole RenderWare binary stream as typed objects (R-ST-12): the top-level chunks of a
//! .dff, .bsp, .txd, .anm, .uva, .dma or .rws file, each decoded by its object's reader
//! (`RpClumpStreamRead`, `RpWorldStreamRead`, `RwTexDictionaryStreamRead`,
//! `RtDictSchemaStreamReadDict`, …) or kept as a raw chunk tree, and the bytes after them.

use std::io::Write;
use std::path::Path;

use crate::anim_chunk::AnimChunk;
use crate::clump::Clump;
use crate::dict::Dict;
use crate::engine::Engine;
use crate::error::{Diagnostic, Error, ErrorKind, Result};
use crate::spline::Spline;
use crate::stream::chunk::split_top_level;
use crate::stream::ids::{
    chunk_label, ANIM_ANIMATION, CLUMP, SPLINE, TEX_DICTIONARY, UV_ANIM_DICT, WORLD,
};
use crate::stream::{version_string, Chunk, ChunkRef, ReadCtx, Writer};
use crate::txd::TexDictionary;
use crate::world::World;

/// One top-level object.
#[derive(Debug, Clone)]
pub enum Object {
    /// A clump (0x10).
    Clump(Box<Clump>),
    /// A world (0x0B).
    World(Box<World>),
    /// A texture dictionary (0x16).
    TexDictionary(Box<TexDictionary>),
    /// A UV-animation dictionary (0x2B).
    UvAnimDict(Box<Dict<AnimChunk>>),
    /// An animation (0x1B).
    Animation(Box<AnimChunk>),
    /// A spline (0x0C).
    Spline(Box<Spline>),
    /// Any other chunk, kept as a lossless tree (DMorph animations, TOC, chunk groups …).
    Other(Chunk),
}

impl Object {
    /// The object's chunk type.
    pub fn type_id(&self) -> u32 {
        match self {
            Object::Clump(_) => CLUMP,
            Object::World(_) => WORLD,
            Object::TexDictionary(_) => TEX_DICTIONARY,
            Object::UvAnimDict(d) => d.chunk_type,
            Object::Animation(_) => ANIM_ANIMATION,
            Object::Spline(_) => SPLINE,
            Object::Other(c) => c.type_id,
        }
    }
}

/// A decoded stream.
#[derive(Debug, Clone, Default)]
pub struct RwFile {
    /// Top-level objects in file order.
    pub objects: Vec<Object>,
    /// Bytes after the last chunk (IMG zero padding or junk), written back unchanged.
    pub trailing: Vec<u8>,
}

/// The result of reading: the file and what the readers noticed on the way.
#[derive(Debug, Clone)]
pub struct ReadOutcome {
    /// The decoded file.
    pub file: RwFile,
    /// Non-fatal findings, in reading order.
    pub diagnostics: Vec<Diagnostic>,
}

/// Reads one top-level chunk into its typed object.
pub fn read_object(c: &ChunkRef<'_>, ctx: &mut ReadCtx<'_>) -> Result<Object> {
    let label = chunk_label(c.type_id);
    let v = c.version();
    if !(0x34000..=0x37002).contains(&v) {
        ctx.diag(
            c.offset,
            format!(
                "{label}: library version {} outside 3.4.0.0–3.7.0.2 (read anyway)",
                version_string(v)
            ),
        );
    }
    let obj = ctx.scope(label, |ctx| {
        Ok(match c.type_id {
            CLUMP => Object::Clump(Box::new(Clump::read(c, ctx)?)),
            WORLD => Object::World(Box::new(World::read(c, ctx)?)),
            TEX_DICTIONARY => Object::TexDictionary(Box::new(TexDictionary::read(c, ctx)?)),
            UV_ANIM_DICT => {
                Object::UvAnimDict(Box::new(Dict::read(c, ANIM_ANIMATION, 0x36000, ctx)?))
            }
            ANIM_ANIMATION => Object::Animation(Box::new(AnimChunk::read(c)?)),
            SPLINE => Object::Spline(Box::new(Spline::read(c)?)),
            _ => Object::Other(Chunk::from_ref(c)),
        })
    })?;
    if c.missing > 0 {
        let kind = ErrorKind::Truncated { needed: c.missing };
        return Err(Error::new(c.offset, kind).within(chunk_label(c.type_id)));
    }
    Ok(obj)
}

impl RwFile {
    /// Reads a whole stream with `engine`'s plugins.
    pub fn read(data: &[u8], engine: &Engine) -> Result<ReadOutcome> {
        let mut ctx = ReadCtx::new(engine);
        let (chunks, trailing) = split_top_level(data);
        let mut objects = Vec::with_capacity(chunks.len());
        for c in &chunks {
            objects.push(read_object(c, &mut ctx)?);
        }
        if !trailing.is_empty() {
            let offset = (data.len() - trailing.len()) as u64;
            let msg = if trailing.iter().all(|&b| b == 0) {
                format!(
                    "{} bytes of zero padding after the last chunk",
                    trailing.len()
                )
            } else {
                format!("{} stray bytes after the last chunk", trailing.len())
            };
            ctx.diag(offset, msg);
        }
        if objects.is_empty() {
            return Err(Error::invalid(0, "no RenderWare chunk in the input"));
        }
        Ok(ReadOutcome {
            file: RwFile {
                objects,
                trailing: trailing.to_vec(),
            },
            diagnostics: ctx.diagnostics,
        })
    }

    /// Writes the stream back, every object re-encoded from its typed model.
    pub fn to_bytes(&self, engine: &Engine) -> Result<Vec<u8>> {
        let mut w = Writer::new();
        for o in &self.objects {
            match o {
                Object::Clump(c) => c.write(engine, &mut w)?,
                Object::World(x) => x.write(engine, &mut w)?,
                Object::TexDictionary(t) => t.write(engine, &mut w)?,
                Object::UvAnimDict(d) => d.write(&mut w),
                Object::Animation(a) => a.write(&mut w),
                Object::Spline(s) => s.write(&mut w),
                Object::Other(c) => c.write(&mut w),
            }
        }
        w.bytes(&self.trailing);
        Ok(w.into_bytes())
    }

    /// The first clump (`RpClumpStreamRead` after `RwStreamFindChunk(rwID_CLUMP)`).
    pub fn clump(&self) -> Option<&Clump> {
        self.objects.iter().find_map(|o| match o {
            Object::Clump(c) => Some(&**c),
            _ => None,
        })
    }

    /// The first clump, mutable.
    pub fn clump_mut(&mut self) -> Option<&mut Clump> {
        self.objects.iter_mut().find_map(|o| match o {
            Object::Clump(c) => Some(&mut **c),
            _ => None,
        })
    }

    /// The first world.
    pub fn world(&self) -> Option<&World> {
        self.objects.iter().find_map(|o| match o {
            Object::World(w) => Some(&**w),
            _ => None,
        })
    }

    /// The first world, mutable.
    pub fn world_mut(&mut self) -> Option<&mut World> {
        self.objects.iter_mut().find_map(|o| match o {
            Object::World(w) => Some(&mut **w),
            _ => None,
        })
    }

    /// The first texture dictionary.
    pub fn tex_dictionary(&self) -> Option<&TexDictionary> {
        self.objects.iter().find_map(|o| match o {
            Object::TexDictionary(t) => Some(&**t),
            _ => None,
        })
    }

    /// The first UV-animation dictionary.
    pub fn uv_anim_dict(&self) -> Option<&Dict<AnimChunk>> {
        self.objects.iter().find_map(|o| match o {
            Object::UvAnimDict(d) => Some(&**d),
            _ => None,
        })
    }
}

/// Writes `bytes` to `path` through a temporary file in the same directory that is renamed
/// into place, so a failure never leaves a half-written file.
pub fn write_file_atomically(path: &Path, bytes: &[u8]) -> Result<()> {
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or_else(|| Path::new("."));
    let name = path
        .file_name()
        .ok_or_else(|| Error::usage(format!("{} is not a file path", path.display())))?;
    let tmp = dir.join(format!(
        ".{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id()
    ));
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = std::fs::remove_file(&tmp);
        return Err(Error::new(
            0,
            ErrorKind::Io(format!("writing {}: {e}", path.display())),
        ));
    }
    Ok(())
}
