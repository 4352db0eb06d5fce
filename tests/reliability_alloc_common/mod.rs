//! Shared body of the allocation and thread tests (`reliability_alloc_*.rs`): each test binary
//! exports one real unit model with `fmi_runtime::export_fmu!` and counts, with a counting
//! `#[global_allocator]`, the heap allocations made inside fmi2DoStep, fmi2GetReal and
//! fmi2SetReal after initialisation. The count is per thread, so the harness's own threads
//! do not disturb it.
#![allow(dead_code)]

use fmi_runtime::c_types::*;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::ffi::{CString, c_char, c_void};
use std::sync::Mutex;

pub struct Counting;

thread_local! {
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: forwards to the system allocator; the counter is a const-initialised thread-local
// Cell, which never allocates.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        // SAFETY: forwarded.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        // SAFETY: forwarded.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, p: *mut u8, layout: Layout, new: usize) -> *mut u8 {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
        // SAFETY: forwarded.
        unsafe { System.realloc(p, layout, new) }
    }
    unsafe fn dealloc(&self, p: *mut u8, layout: Layout) {
        // SAFETY: forwarded.
        unsafe { System.dealloc(p, layout) }
    }
}

/// Allocations made by `f` on this thread.
pub fn allocations(f: impl FnOnce()) -> usize {
    let before = COUNT.with(|c| c.get());
    f();
    COUNT.with(|c| c.get()) - before
}

pub type Log = Mutex<Vec<(i32, String)>>;

extern "C" fn logger6(
    env: *mut c_void,
    _name: *const c_char,
    status: fmi2Status,
    _category: *const c_char,
    _fmt: *const c_char,
    arg: *const c_char,
) {
    // SAFETY: env is the boxed Log of the harness; arg is the "%s" string.
    let log = unsafe { &*(env as *const Log) };
    // SAFETY: as above.
    let text = unsafe { std::ffi::CStr::from_ptr(arg) }
        .to_string_lossy()
        .into_owned();
    log.lock().unwrap().push((status.0, text));
}

/// Callbacks with a fixed-argument logger used as the variadic one (see
/// fmi-runtime/tests/common for why this is valid on the ABIs these tests build for).
pub fn callbacks(log: &Log) -> Box<fmi2CallbackFunctions> {
    type Fixed = extern "C" fn(
        *mut c_void,
        *const c_char,
        fmi2Status,
        *const c_char,
        *const c_char,
        *const c_char,
    );
    let f: Fixed = logger6;
    // SAFETY: function pointers of the same size; one `char*` variadic argument.
    let logger = Some(unsafe {
        std::mem::transmute::<
            Fixed,
            unsafe extern "C" fn(
                fmi2ComponentEnvironment,
                fmi2String,
                fmi2Status,
                fmi2String,
                fmi2String,
                ...
            ),
        >(f)
    });
    Box::new(fmi2CallbackFunctions {
        logger,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: (log as *const Log).cast_mut().cast(),
    })
}

pub fn cstring(s: &str) -> CString {
    CString::new(s).unwrap()
}
