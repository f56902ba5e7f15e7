//! The control loop's tick allocates nothing once running, on the simulator and at the tank (the
//! Rust emulator on a pty), with recording on and the interface's queue fed: an allocation can
//! take a lock inside the allocator, and the loop runs at real-time priority beside threads that
//! do not. Counted by a global allocator that counts, per thread, on the thread that ticks.
//! (A key press may allocate: its command and what the controller says about it.)

mod common;

use robofish::backends::Backend;
use robofish::backends::sim::SimBackend;
use robofish::cli::session::static_info;
use robofish::config::FishFile;
use robofish::control::{Controller, OperatorCommand};
use robofish::live::control_loop::ControlLoop;
use robofish::live::{LoopMessage, Snapshot, Stepper};
use robofish::model::{FishModel, HydroModel, ServoModel};
use robofish::recording::RecordingTarget;
use robofish::recording::writer::Recorder;
use robofish::sim::SwimSettings;
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

struct CountingAllocator;

thread_local! {
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn count() {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: forwards to the system allocator; the count is a const-initialised thread local
// (no lazy initialisation, no destructor), safe to touch from inside the allocator.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn allocations() -> u64 {
    ALLOCATIONS.with(Cell::get)
}

/// Ticks `backend` as the real-time loop does (recording on, snapshots to a drained queue) and
/// returns the allocations made on this thread over `counted` ticks after a warm-up.
fn allocations_per_tick(file: &FishFile, backend: Box<dyn Backend>, name: &str) -> f64 {
    let start = SwimSettings::defaults(&file.fish);
    let mut controller =
        Controller::new(file.fish.clone(), file.limits, start, HydroModel::Lighthill);
    controller.apply(OperatorCommand::Arm);
    let dir = common::temp_dir(&format!("loop-alloc-{name}"));
    let recorder = Recorder::start(
        &RecordingTarget::file(dir.join("run.rrd")),
        static_info(file, name, 50.0),
    )
    .unwrap();
    let (snapshots, interface) = std::sync::mpsc::sync_channel::<Snapshot>(256);
    let drain = std::thread::spawn(move || interface.iter().count());
    let (commands, receiver) = std::sync::mpsc::channel::<LoopMessage>();
    let mut control = ControlLoop::new(
        Stepper::new(controller, backend),
        recorder.handle(),
        50.0,
        snapshots,
        receiver,
    );
    // Warm-up: the first tail beats fill the live metrics' window, the queues find their size.
    for _ in 0..300 {
        assert!(control.tick(0.0));
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    let counted = 500;
    let before = allocations();
    for _ in 0..counted {
        assert!(control.tick(0.0));
        std::thread::sleep(std::time::Duration::from_millis(2));
    }
    let made = allocations() - before;
    drop(commands);
    let summary = control.finish();
    assert_eq!(summary.ticks, 800);
    recorder.finish();
    drain.join().unwrap();
    made as f64 / counted as f64
}

fn prototype() -> FishFile {
    FishFile::prototype()
}

#[test]
fn a_simulator_tick_allocates_nothing() {
    let file = prototype();
    let start = SwimSettings::defaults(&file.fish);
    let model = FishModel::new(file.fish.clone(), HydroModel::Lighthill, ServoModel::Lag);
    let backend = SimBackend::new(model, &start, file.dt_s, file.calibration).unwrap();
    let per_tick = allocations_per_tick(&file, Box::new(backend), "sim");
    println!("simulator: {per_tick} allocations a tick");
    assert_eq!(per_tick, 0.0);
}

#[test]
fn a_tank_tick_allocates_nothing() {
    let file = prototype();
    let port = common::temp_dir("loop-alloc-port").join("tty");
    let board = robofish::tank::emulator::Emulator::start(
        &port,
        robofish::tank::fish_limits::board_limits(&file),
        robofish::tank::fish_limits::servo_rate_us_per_s(&file),
    )
    .unwrap();
    let backend =
        robofish::backends::tank::TankBackend::connect(&port, file.fish.clone(), file.calibration)
            .unwrap();
    let per_tick = allocations_per_tick(&file, Box::new(backend), "tank");
    println!("tank: {per_tick} allocations a tick");
    drop(board);
    assert_eq!(per_tick, 0.0);
}
