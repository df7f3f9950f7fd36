//! `rwkit check FILE`: parse fully and validate. Exit 0 when valid (notes are printed),
//! exit 1 with one line naming the chunk path and byte offset when not — whatever the input.

use std::path::Path;
use std::process::ExitCode;

use rw_core::RwFile;

pub fn run(file: &Path) -> ExitCode {
    let bytes = match std::fs::read(file) {
        Ok(b) => b,
        Err(e) => {
            println!("{}: cannot read: {e}", file.display());
            return ExitCode::FAILURE;
        }
    };
    // A reader bug must still end as "invalid", never as another exit status.
    let outcome = std::panic::catch_unwind(|| check_bytes(&bytes));
    match outcome {
        Ok(Ok(notes)) => {
            for n in &notes {
                println!("note: {n}");
            }
            println!("{}: ok", file.display());
            ExitCode::SUCCESS
        }
        Ok(Err(line)) => {
            println!("{}: {line}", file.display());
            ExitCode::FAILURE
        }
        Err(_) => {
            println!("{}: internal error while reading", file.display());
            ExitCode::FAILURE
        }
    }
}

/// The notes of a valid file, or the one line saying why it is not valid.
pub fn check_bytes(bytes: &[u8]) -> Result<Vec<String>, String> {
    let engine = crate::plugins::engine()?;
    let out = RwFile::read(bytes, &engine).map_err(|e| e.to_string())?;
    if let Some(d) = out.diagnostics.iter().find(|d| d.invalid) {
        return Err(d.to_string());
    }
    // DMorph animations (0x1E) are kept raw by rw-core; rw-anim validates them.
    for o in &out.file.objects {
        if let rw_core::Object::Other(c) = o {
            if c.type_id == rw_anim::dmorph::DMORPH_ANIMATION_ID {
                rw_anim::dmorph::DMorphAnimation::from_chunk(c)
                    .map_err(|e| format!("dmorph animation: {e}"))?;
            }
        }
    }
    // Writing back must succeed and reproduce the input.
    let back = out.file.to_bytes(&engine).map_err(|e| e.to_string())?;
    if back != bytes {
        let at = back
            .iter()
            .zip(bytes)
            .position(|(a, b)| a != b)
            .unwrap_or(back.len().min(bytes.len()));
        return Err(format!("writing back differs from the input at 0x{at:X}"));
    }
    Ok(out.diagnostics.iter().map(|d| d.to_string()).collect())
}
