//! Writing the `.fmu` archive: a zip with `modelDescription.xml`,
//! `binaries/linux64/<modelIdentifier>.so` and `documentation/index.html`.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use zip::write::SimpleFileOptions;

use crate::html::documentation_html;
use crate::variable::ModelInfo;
use crate::xml::model_description_xml;

/// The FMI 2.0 platform folder of the machine building the archive.
pub fn platform_folder() -> Result<&'static str, String> {
    match (std::env::consts::OS, std::env::consts::ARCH) {
        ("linux", "x86_64") => Ok("linux64"),
        ("linux", "x86") => Ok("linux32"),
        (os, arch) => Err(format!("no FMI 2.0 platform folder for {os}/{arch}")),
    }
}

/// Zip entry names use forward slashes and no `./` prefix (FMI 2.0 section 2.4).
pub fn entry_names(info: &ModelInfo) -> Result<[String; 3], String> {
    Ok([
        "modelDescription.xml".to_string(),
        format!("binaries/{}/{}.so", platform_folder()?, info.model_identifier),
        "documentation/index.html".to_string(),
    ])
}

/// Writes `<out_dir>/<modelIdentifier>.fmu` from the built shared library.
pub fn write_fmu(info: &ModelInfo, shared_library: &Path, out_dir: &Path) -> Result<PathBuf, String> {
    info.check()?;
    let library = std::fs::read(shared_library)
        .map_err(|e| format!("cannot read the shared library {}: {e}", shared_library.display()))?;
    std::fs::create_dir_all(out_dir).map_err(|e| format!("cannot create {}: {e}", out_dir.display()))?;
    let path = out_dir.join(format!("{}.fmu", info.model_identifier));
    let file = File::create(&path).map_err(|e| format!("cannot create {}: {e}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let [xml_name, library_name, doc_name] = entry_names(info)?;
    let entries: [(String, Vec<u8>); 3] = [
        (xml_name, model_description_xml(info).into_bytes()),
        (library_name, library),
        (doc_name, documentation_html(info).into_bytes()),
    ];
    for (name, bytes) in entries {
        zip.start_file(name.as_str(), options).map_err(|e| format!("zip {name}: {e}"))?;
        zip.write_all(&bytes).map_err(|e| format!("zip {name}: {e}"))?;
    }
    zip.finish().map_err(|e| format!("zip {}: {e}", path.display()))?;
    Ok(path)
}

/// Entry point for each FMU crate's `pack` binary: `pack <shared library> <out dir>`.
pub fn pack_main(info: &ModelInfo) -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().collect();
    if args.len() != 3 {
        eprintln!("usage: {} <path to lib{}.so> <output directory>", args[0], info.model_identifier);
        return std::process::ExitCode::from(2);
    }
    match write_fmu(info, Path::new(&args[1]), Path::new(&args[2])) {
        Ok(path) => {
            println!("wrote {}", path.display());
            std::process::ExitCode::SUCCESS
        }
        Err(message) => {
            eprintln!("error: {message}");
            std::process::ExitCode::FAILURE
        }
    }
}
