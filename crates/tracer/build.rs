//! Embeds the build commit (see `build_git.rs`): `tracer::BUILD_COMMIT` and `tracer::BUILD_DIRTY`.
include!("build_git.rs");

fn main() {
    emit_git_info("TRACER");
}
