//! `cargo xtask animate RESULT.csv`: the self-contained 3D animation page of a result
//! (`pneumatic_robot_tools::animation` computes the scene with the model's kinematics), the
//! page's script bundled from `web/` (three.js and esbuild from the npm registry, pinned by
//! `web/package-lock.json`, installed with `npm ci`), and the geometry read from an FMU's start
//! values.

use super::{root, run, Result};
use pneumatic_robot::physics::PlantParameters;
use pneumatic_robot_tools::animation::{
    frame_rows, geometry_source, html, parse_setting, run_parameters, scene, Recording, Setting,
};
use std::collections::BTreeMap;
use std::fs;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::Command;

#[derive(clap::Args)]
pub struct AnimateArgs {
    /// A result CSV of the plant or closed-loop FMU (fmpy's, or any importer's): time, `phi[1]`,
    /// `phi[2]` (or an FMI 3 column phi), optionally phi_des and p.
    pub result: PathBuf,
    /// The page to write (default: the CSV's name with _animation.html).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Take the geometry from this FMU's start values (FMI 2 or FMI 3; default: the model's
    /// defaults, which are the start values of the FMUs built here).
    #[arg(long)]
    pub fmu: Option<PathBuf>,
    /// A physical parameter of the plant that the run changed, NAME=VALUE (e.g. plant.r_t=0.06),
    /// over the FMU's start values; repeatable. Other names, and values the model refuses, are
    /// errors.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    pub set: Vec<String>,
    /// The page's title (default: the CSV's file name).
    #[arg(long)]
    pub title: Option<String>,
}

/// `web/node_modules` installed from the lock file when missing or older than the lock file,
/// then the scene script bundled into `target/web/scene.js`; returns the bundle's text.
pub fn bundle_script() -> Result<String> {
    let web = root().join("web");
    let lock = web.join("package-lock.json");
    let installed = web.join("node_modules/.package-lock.json");
    let modified = |p: &Path| fs::metadata(p).and_then(|m| m.modified()).ok();
    let stale = match (modified(&installed), modified(&lock)) {
        (Some(i), Some(l)) => i < l,
        _ => true,
    };
    let npm = |args: &[&str]| -> Result<()> {
        run(Command::new("npm").args(args).current_dir(&web)).map_err(|e| {
            format!("{e}\n(the animation page bundles three.js with npm: install Node.js and npm, e.g. apt-get install nodejs npm)")
        })
    };
    if stale {
        npm(&["ci", "--no-audit", "--no-fund", "--loglevel=error"])?;
    }
    npm(&["run", "--silent", "build", "--", "--log-level=warning"])?;
    let bundle = root().join("target/web/scene.js");
    fs::read_to_string(&bundle).map_err(|e| format!("cannot read {}: {e}", bundle.display()))
}

/// The start values of an FMU's Real, Integer and Boolean variables by FMI 2 scalar name: an
/// FMI 3 array `plant.gamma` with start "a b c" gives `plant.gamma[1]` … `plant.gamma[3]`.
pub fn fmu_start_values(fmu: &Path) -> Result<BTreeMap<String, f64>> {
    let file = fs::File::open(fmu).map_err(|e| format!("cannot open {}: {e}", fmu.display()))?;
    let mut archive = zip::ZipArchive::new(file).map_err(|e| format!("{} is not an FMU (zip): {e}", fmu.display()))?;
    let mut xml = String::new();
    archive
        .by_name("modelDescription.xml")
        .map_err(|e| format!("{}: no modelDescription.xml: {e}", fmu.display()))?
        .read_to_string(&mut xml)
        .map_err(|e| format!("{}: cannot read modelDescription.xml: {e}", fmu.display()))?;
    start_values(&xml).map_err(|e| format!("{}: {e}", fmu.display()))
}

fn parse_start(text: &str) -> Option<f64> {
    match text {
        "true" => Some(1.0),
        "false" => Some(0.0),
        t => t.parse().ok(),
    }
}

/// The start values of a model description's text (see [`fmu_start_values`]).
pub fn start_values(xml: &str) -> Result<BTreeMap<String, f64>> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut out = BTreeMap::new();
    // FMI 2: the name is on <ScalarVariable>, the start on its child <Real>/<Integer>/<Boolean>.
    let mut scalar_name: Option<String> = None;
    loop {
        let event = reader.read_event().map_err(|e| format!("modelDescription.xml: {e}"))?;
        let (element, is_start) = match &event {
            Event::Start(e) => (e, true),
            Event::Empty(e) => (e, false),
            Event::End(e) if e.name().as_ref() == b"ScalarVariable" => {
                scalar_name = None;
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let tag = String::from_utf8_lossy(element.name().as_ref()).to_string();
        let mut name = None;
        let mut start = None;
        for attribute in element.attributes().flatten() {
            let value = attribute
                .unescape_value()
                .map_err(|e| format!("modelDescription.xml: {e}"))?
                .to_string();
            match attribute.key.as_ref() {
                b"name" => name = Some(value),
                b"start" => start = Some(value),
                _ => {}
            }
        }
        if tag == "ScalarVariable" {
            scalar_name = if is_start { name } else { None };
            continue;
        }
        let Some(start) = start else { continue };
        let fmi2 = matches!(tag.as_str(), "Real" | "Integer" | "Boolean");
        let fmi3 = matches!(tag.as_str(), "Float64" | "Float32" | "Int32" | "Boolean");
        let name = match (&scalar_name, name) {
            (Some(n), None) if fmi2 => n.clone(),
            (None, Some(n)) if fmi3 => n,
            _ => continue,
        };
        let parts: Vec<&str> = start.split_whitespace().collect();
        let values: Option<Vec<f64>> = parts.iter().map(|p| parse_start(p)).collect();
        let values = values.ok_or_else(|| format!("variable {name}: start value {start:?} is not a number"))?;
        match values.as_slice() {
            [one] if !(fmi3 && is_start) => {
                out.insert(name, *one);
            }
            many => {
                for (k, v) in many.iter().enumerate() {
                    out.insert(format!("{name}[{}]", k + 1), *v);
                }
            }
        }
    }
    Ok(out)
}

/// What `animate` draws, every argument checked before any work (npm, the page) starts.
struct Prepared {
    recording: Recording,
    params: PlantParameters,
    title: String,
    source: String,
    out: PathBuf,
}

/// Reads and checks `args`: the `--set` values (a physical parameter of the plant each, with
/// a value the model accepts), the FMU's start values and the result CSV.
fn prepare(args: &AnimateArgs) -> Result<Prepared> {
    let settings: Vec<Setting> = args.set.iter().map(|item| parse_setting(item)).collect::<Result<_>>()?;
    let start = match &args.fmu {
        Some(fmu) => fmu_start_values(fmu)?,
        None => BTreeMap::new(),
    };
    let params = run_parameters(&start, &settings).map_err(|e| match &args.fmu {
        Some(fmu) => format!("{}: {e}", fmu.display()),
        None => e,
    })?;
    let recording = Recording::read(&args.result)?;
    let file_name = args
        .result
        .file_name()
        .map(|n| n.to_string_lossy().to_string())
        .unwrap_or_default();
    let fmu_name = args.fmu.as_ref().map(|fmu| {
        fmu.file_name()
            .map(|n| n.to_string_lossy().to_string())
            .unwrap_or_default()
    });
    let geometry = geometry_source(fmu_name.as_deref(), &settings);
    let frames = frame_rows(&recording.time).len();
    let out = args.out.clone().unwrap_or_else(|| {
        let stem = args
            .result
            .file_stem()
            .map(|s| s.to_string_lossy().to_string())
            .unwrap_or_default();
        args.result.with_file_name(format!("{stem}_animation.html"))
    });
    Ok(Prepared {
        recording,
        params,
        title: args.title.clone().unwrap_or_else(|| file_name.clone()),
        source: format!("Recorded run {file_name}, {frames} frames; {geometry}."),
        out,
    })
}

/// Writes the page of a checked run; returns its path.
fn write_page(run: &Prepared, script: &str) -> Result<PathBuf> {
    let scene = scene(&run.recording, &run.params);
    let page = html(&scene, &run.title, &run.source, script)?;
    let out = &run.out;
    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    }
    fs::write(out, page).map_err(|e| format!("cannot write {}: {e}", out.display()))?;
    let bytes = fs::metadata(out).map(|m| m.len()).unwrap_or(0);
    eprintln!("wrote {} ({} frames, {bytes} bytes)", out.display(), scene.t.len());
    Ok(out.clone())
}

/// Writes the page of `args.result`; returns its path.
pub fn animate(args: &AnimateArgs, script: &str) -> Result<PathBuf> {
    write_page(&prepare(args)?, script)
}

/// `cargo xtask animate`: the arguments checked first, then the script bundled.
pub fn animate_command(args: &AnimateArgs) -> Result<()> {
    let run = prepare(args)?;
    let script = bundle_script()?;
    write_page(&run, &script).map(|_| ())
}

/// The scenarios of `examples/reference_scenario.py` that `cargo xtask demo` animates, with
/// the page titles.
const DEMO_SCENARIOS: [(&str, &str); 2] = [
    ("s1", "S1: sine reference, noise and delay on"),
    ("s2", "S2: waypoint moves"),
];

/// `results/s1_animation.html` and `results/s2_animation.html` from the demo's CSVs (geometry
/// from the closed-loop FMU it ran), then the GIFs `docs/images/s{1,2}_animation.gif` from
/// the pages by `examples/animation_gif.py` (headless Chromium; skipped with a message when
/// Chromium is missing).
pub fn demo_pages(python: &Path) -> Result<()> {
    let script = bundle_script()?;
    let results = root().join("results");
    let fmu = super::fmu_dir().join("PneumaticRobot.fmu");
    let mut pages = Vec::new();
    for (name, title) in DEMO_SCENARIOS {
        let args = AnimateArgs {
            result: results.join(format!("{name}.csv")),
            out: Some(results.join(format!("{name}_animation.html"))),
            fmu: Some(fmu.clone()),
            set: Vec::new(),
            title: Some(title.to_string()),
        };
        pages.push(animate(&args, &script)?);
    }
    let mut gif = Command::new(python);
    gif.arg(root().join("examples/animation_gif.py"));
    for (page, (name, _)) in pages.iter().zip(DEMO_SCENARIOS) {
        gif.arg(page)
            .arg(root().join(format!("docs/images/{name}_animation.gif")));
    }
    run(&mut gif)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn start_values_of_fmi2_scalars_and_fmi3_arrays() {
        let fmi2 = r#"<fmiModelDescription><ModelVariables>
            <ScalarVariable name="plant.gamma[1]" valueReference="1"><Real start="1.5"/></ScalarVariable>
            <ScalarVariable name="plant.noise.enabled" valueReference="2"><Boolean start="true"/></ScalarVariable>
            <ScalarVariable name="phi[1]" valueReference="3"><Real/></ScalarVariable>
            </ModelVariables></fmiModelDescription>"#;
        let v = start_values(fmi2).unwrap();
        assert_eq!(v.get("plant.gamma[1]"), Some(&1.5));
        assert_eq!(v.get("plant.noise.enabled"), Some(&1.0));
        assert_eq!(v.len(), 2);
        let fmi3 = r#"<fmiModelDescription><ModelVariables>
            <Float64 name="plant.r_b" valueReference="1" start="0.05"/>
            <Float64 name="plant.gamma" valueReference="2" start="1 2 3.5"><Dimension start="3"/></Float64>
            <Float64 name="plant.one" valueReference="3" start="4"><Dimension start="1"/></Float64>
            </ModelVariables></fmiModelDescription>"#;
        let v = start_values(fmi3).unwrap();
        assert_eq!(v.get("plant.r_b"), Some(&0.05));
        assert_eq!(v.get("plant.gamma[3]"), Some(&3.5));
        assert_eq!(v.get("plant.one[1]"), Some(&4.0));
        assert!(start_values(r#"<a><Float64 name="x" start="abc"/></a>"#).is_err());
    }
}
