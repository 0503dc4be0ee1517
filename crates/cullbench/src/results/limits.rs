//! The limits cullbench enforces on what it is asked to do, each with its reason. Every command
//! and file format checks against these before any work starts (docs/bad-input-and-limits.md, "Limits").

/// Largest image side in pixels: 16384 x 16384 x 3 bytes is 768 MiB per image, and a run keeps
/// one image per cell of a mesh in memory.
pub const MAX_IMAGE_SIDE: u32 = 16384;
/// Most worker threads: beyond this the OS refuses threads in ways that differ from try to try;
/// no machine this harness targets has more cores.
pub const MAX_THREADS: usize = 1024;
/// Most repetitions (timed rounds) per cell: 10,000 rounds of the smallest cell already take
/// hours, and the count is stored as a 32-bit number.
pub const MAX_REPETITIONS: i64 = 10_000;
/// Most warm-up renders per cell.
pub const MAX_WARMUP: i64 = 1_000;
/// Timed passes a round may take per cell (an experiment's `passes`).
pub const MAX_PASSES: u32 = 10;
/// Renders shorter than this are dominated by timer and scheduling noise that the A/A control (a
/// long render) does not show: the run warns about them and `compare` does not judge their times.
pub const MIN_RELIABLE_SAMPLE_S: f64 = 0.010;
/// Smallest angle threshold in degrees: below this the f32 threshold's cosine is 1 and labels
/// would read `angle-0`.
pub const MIN_ANGLE_DEG: f64 = 1e-3;
/// Most cells per mesh (modes x angles x kernels): the paper's tables have 4 to 36; every cell
/// of a mesh keeps its image in memory until the mesh is done.
pub const MAX_CELLS: usize = 2_000;
/// Most groups (meshes x conditions) in one experiment: each is a separate preparation and a
/// report section; the sensitivity study has 17 conditions x 3 meshes.
pub const MAX_GROUPS: usize = 2_000;
/// What a cell keeps per pixel while its mesh runs: the image (3 bytes), the primary hit ids (4)
/// and the counting render's tests per pixel (4), plus the difference image's share (3), rounded
/// up for the allocator (the held-out case: 50,000 angle cells at 128x96 needed about 24 GB, 39
/// bytes per cell pixel with the prepared meshes).
pub const BYTES_PER_CELL_PIXEL: u64 = 40;
/// The most image memory one group may need (cells x pixels x [`BYTES_PER_CELL_PIXEL`]): 8 GB, a
/// third of the 24 GiB machines this runs on.
pub const MAX_GROUP_IMAGE_BYTES: u64 = 8_000_000_000;
/// Most cells in one run (all groups): what a run folder may hold too. Above it `report` needed
/// minutes and gigabytes (10,000 cells of a 6 MB summary.csv: 38 s and 2 GB); the sensitivity
/// study, the largest committed run, has 714.
pub const MAX_RUN_CELLS: usize = 5_000;
/// The load (other processes' CPU, in cores, `run::yardstick::LoadMeter`) above which a round
/// counts as run on a busy machine: a quarter of a core; an idle 2-core machine reads a few
/// hundredths, a `yes` hog about 1.
pub const BUSY_CORES: f64 = 0.25;
