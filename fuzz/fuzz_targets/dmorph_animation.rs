//! Fuzzes the DMorph animation (.dma) reader: see `rw_core_fuzz::run`.
#![no_main]

use libfuzzer_sys::fuzz_target;
use rw_core_fuzz::{run, Target};

fuzz_target!(|data: &[u8]| {
    run(Target::DMorphAnimation, data);
});
