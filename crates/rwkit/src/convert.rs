//! `rwkit convert IN OUT`: read a file and write it back from the typed objects.

use std::path::Path;

use rw_core::file::write_file_atomically;
use rw_core::RwFile;

pub fn run(input: &Path, output: &Path, strip_padding: bool) -> Result<(), String> {
    let bytes = std::fs::read(input).map_err(|e| format!("{}: {e}", input.display()))?;
    let engine = crate::plugins::engine()?;
    let mut out = RwFile::read(&bytes, &engine).map_err(|e| format!("{}: {e}", input.display()))?;
    if strip_padding {
        out.file.trailing.clear();
    }
    let written = out.file.to_bytes(&engine).map_err(|e| e.to_string())?;
    write_file_atomically(output, &written).map_err(|e| e.to_string())?;
    eprintln!(
        "{} -> {} ({} bytes)",
        input.display(),
        output.display(),
        written.len()
    );
    Ok(())
}
