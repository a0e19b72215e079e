//! Writing the `.fmu` archive: a zip with `modelDescription.xml`, one
//! `binaries/<platform>/<modelIdentifier>.<so|dll>` per platform it is given and
//! `documentation/index.html` (FMI 2.0 section 2.4).

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use zip::write::SimpleFileOptions;

use crate::html::documentation_html;
use crate::platform::LibraryInfo;
use crate::variable::ModelInfo;
use crate::xml::model_description_xml;

/// A built FMU library with what its headers say about it.
pub struct Library {
    pub info: LibraryInfo,
    pub bytes: Vec<u8>,
}

impl Library {
    pub fn read(path: &Path) -> Result<Library, String> {
        let bytes = std::fs::read(path).map_err(|e| format!("cannot read the library {}: {e}", path.display()))?;
        let info = LibraryInfo::read(&bytes).map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(Library { info, bytes })
    }

    /// Its entry in the archive. Zip entry names use forward slashes and no `./` prefix.
    pub fn entry_name(&self, model: &ModelInfo) -> String {
        let platform = self.info.platform;
        format!("binaries/{}/{}.{}", platform.folder(), model.model_identifier, platform.extension())
    }
}

/// Writes `<out_dir>/<modelIdentifier>.fmu` with every library given, at most one per
/// platform, in platform order.
pub fn write_fmu(info: &ModelInfo, libraries: &[&Path], out_dir: &Path) -> Result<PathBuf, String> {
    info.check()?;
    let mut libraries = libraries.iter().map(|path| Library::read(path)).collect::<Result<Vec<_>, _>>()?;
    if libraries.is_empty() {
        return Err("no library to pack".to_string());
    }
    libraries.sort_by_key(|library| library.info.platform);
    if let Some(pair) = libraries.windows(2).find(|pair| pair[0].info.platform == pair[1].info.platform) {
        return Err(format!("two libraries for the platform {}", pair[0].info.platform));
    }
    let platforms: Vec<LibraryInfo> = libraries.iter().map(|library| library.info.clone()).collect();

    std::fs::create_dir_all(out_dir).map_err(|e| format!("cannot create {}: {e}", out_dir.display()))?;
    let path = out_dir.join(format!("{}.fmu", info.model_identifier));
    let file = File::create(&path).map_err(|e| format!("cannot create {}: {e}", path.display()))?;
    let mut zip = zip::ZipWriter::new(file);
    let options = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let mut entries = vec![("modelDescription.xml".to_string(), model_description_xml(info).into_bytes())];
    entries.extend(libraries.into_iter().map(|library| (library.entry_name(info), library.bytes)));
    entries.push(("documentation/index.html".to_string(), documentation_html(info, &platforms).into_bytes()));
    for (name, bytes) in entries {
        zip.start_file(name.as_str(), options).map_err(|e| format!("zip {name}: {e}"))?;
        zip.write_all(&bytes).map_err(|e| format!("zip {name}: {e}"))?;
    }
    zip.finish().map_err(|e| format!("zip {}: {e}", path.display()))?;
    Ok(path)
}

/// Entry point for each FMU crate's `pack` binary: `pack <library>... <out dir>`, one
/// library per platform (an ELF .so for linux64, a PE .dll for win64, told apart by their
/// headers, not their names).
pub fn pack_main(info: &ModelInfo) -> std::process::ExitCode {
    let args: Vec<String> = std::env::args().collect();
    if args.len() < 3 {
        eprintln!("usage: {} <lib{id}.so | {id}.dll>... <output directory>", args[0], id = info.model_identifier);
        return std::process::ExitCode::from(2);
    }
    let (out_dir, libraries) = args[1..].split_last().expect("at least two arguments");
    let libraries: Vec<&Path> = libraries.iter().map(Path::new).collect();
    match write_fmu(info, &libraries, Path::new(out_dir)) {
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
