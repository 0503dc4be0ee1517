//! The one place that names modes and cells: the words of experiment files and of `summary.csv`
//! (`none`, `angle-30-cosine`, `distance-simd`), parsed and printed here only. A mode's
//! properties come from the tracer (`CullMode::is_conservative`, `CullMode::is_accelerator`).

use tracer::{AngleForm, CullMode, Kernel};

/// The yardstick's mode label in raw.csv (`run::yardstick`): a fixed workload timed once per
/// round, not a cell.
pub const YARDSTICK: &str = "yardstick";

/// Every mode name an experiment file or the CLI accepts, in the order messages list them.
pub const MODE_NAMES: [&str; 6] = ["none", "angle", "distance", "sphere", "bvh", "embree"];

/// The mode called `name`; `angle` is `Some` exactly for `angle` (its threshold and form).
/// `None` for an unknown name or an angle given to another mode (or missing for `angle`).
pub fn parse_mode(name: &str, angle: Option<(f32, AngleForm)>) -> Option<CullMode> {
    match (name, angle) {
        ("angle", Some((angle_deg, form))) => Some(CullMode::Angle { angle_deg, form }),
        ("none", None) => Some(CullMode::None),
        ("distance", None) => Some(CullMode::Distance),
        ("sphere", None) => Some(CullMode::Sphere),
        ("bvh", None) => Some(CullMode::Bvh),
        ("embree", None) => Some(CullMode::Embree),
        _ => None,
    }
}

/// `acos` (the paper's) or `cosine`.
pub fn parse_angle_form(s: &str) -> Option<AngleForm> {
    [AngleForm::Acos, AngleForm::Cosine].into_iter().find(|f| f.name() == s)
}

/// `scalar`, `simd`, `fma` or `eye`.
pub fn parse_kernel(s: &str) -> Option<Kernel> {
    [Kernel::Scalar, Kernel::Simd, Kernel::Fma, Kernel::Eye].into_iter().find(|k| k.name() == s)
}

/// A cell's label: the mode's, with `-simd` for the SIMD kernel (`distance-simd`).
pub fn cell_label(m: &CullMode, k: Kernel) -> String {
    match (k, m) {
        (Kernel::Simd, m) if !m.is_accelerator() => format!("{}-simd", mode_label(m)),
        (Kernel::Fma, m) if !m.is_accelerator() => format!("{}-fma", mode_label(m)),
        (Kernel::Eye, m) if !m.is_accelerator() => format!("{}-eye", mode_label(m)),
        _ => mode_label(m),
    }
}

/// A stable label for a mode: `none`, `distance`, `angle-30`, `angle-30-cosine`.
pub fn mode_label(m: &CullMode) -> String {
    match m {
        CullMode::Angle { angle_deg, form } => {
            let a = fmt_angle(*angle_deg);
            match form {
                AngleForm::Acos => format!("angle-{a}"),
                AngleForm::Cosine => format!("angle-{a}-cosine"),
            }
        }
        other => other.name().to_string(),
    }
}

/// Names an experiment may not have: its tables are `<name>.md` and `<name>_table.csv` beside these
/// files, and in a reproduce folder `<name>/` is a folder beside these (compared ignoring case, for
/// case-insensitive file systems).
pub const RESERVED_NAMES: [&str; 8] = ["REPORT", "claims", "summary", "raw", "manifest", "images", "plots", "README"];

/// The longest experiment name: it becomes file names (`<name>_table.csv`, `<name>.json` in a
/// store), which file systems cap at 255 bytes.
pub const MAX_EXPERIMENT_NAME: usize = 64;

/// An experiment's name names files and folders, so it must be letters, digits, `-` or `_`
/// (no path separators, no `..`) and not one of [`RESERVED_NAMES`].
pub fn check_experiment_name(name: &str) -> Result<(), String> {
    if name.len() > MAX_EXPERIMENT_NAME {
        return Err(format!(
            "{:?} is {} characters long; a name is at most {MAX_EXPERIMENT_NAME} (it names files)",
            crate::results::escape::excerpt(name, 40),
            name.chars().count()
        ));
    }
    if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_') {
        return Err(format!("{:?} must be letters, digits, - or _", crate::results::escape::excerpt(name, 80)));
    }
    if RESERVED_NAMES.iter().any(|r| r.eq_ignore_ascii_case(name)) {
        return Err(format!(
            "{name:?} is the name of a file or folder every run writes ({}); choose another (a file named so \
             needs `name = \"...\"`)",
            RESERVED_NAMES.join(", ")
        ));
    }
    Ok(())
}

/// An angle as labels print it: `30`, `22.5`.
pub fn fmt_angle(a: f32) -> String {
    if a.fract() == 0.0 { format!("{a:.0}") } else { format!("{a}") }
}

/// How a callgrind dump of one cell's render is named (`run::instructions`, read by
/// `analysis::ab::parse_callgrind`): this prefix, then `<mesh> <mode>`.
pub const INSTRUCTIONS_DUMP_PREFIX: &str = "cullbench-cell ";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_mode_name_parses_and_labels_round_trip() {
        for name in MODE_NAMES {
            let angle = (name == "angle").then_some((30.0, AngleForm::Acos));
            let m = parse_mode(name, angle).unwrap();
            assert_eq!(m.name(), name);
            assert!(parse_mode(name, if angle.is_some() { None } else { Some((1.0, AngleForm::Acos)) }).is_none());
        }
        assert_eq!(mode_label(&CullMode::Angle { angle_deg: 22.5, form: AngleForm::Cosine }), "angle-22.5-cosine");
        assert_eq!(cell_label(&CullMode::Distance, Kernel::Simd), "distance-simd");
        assert_eq!(cell_label(&CullMode::Bvh, Kernel::Simd), "bvh");
        assert_eq!(parse_kernel("simd"), Some(Kernel::Simd));
        assert_eq!(parse_angle_form("cosine"), Some(AngleForm::Cosine));
        assert_eq!(parse_kernel("gpu"), None);
    }
}
