//! Writing the `.fmu` archive: a zip with `modelDescription.xml`, one
//! `binaries/<platform>/<modelIdentifier>.<so|dll>` per platform it is given,
//! `documentation/index.html` and the licence texts it links (FMI 2.0 section 2.4, FMI
//! 3.0 section 2.5), for either version of the standard.
//! Entries carry the zip format's fixed default time and the description's
//! `generationDateAndTime` comes from `SOURCE_DATE_EPOCH` (the commit time of the sources,
//! set by scripts/build-fmus.sh), so two packs of one commit are byte-identical.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};

use zip::write::SimpleFileOptions;

use crate::html::documentation_html;
use crate::platform::LibraryInfo;
use crate::variable::ModelInfo;
use crate::version::FmiVersion;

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
    pub fn entry_name(&self, model: &ModelInfo, version: FmiVersion) -> String {
        let platform = self.info.platform;
        format!("binaries/{}/{}.{}", version.binaries_folder(platform), model.model_identifier, platform.extension())
    }
}

/// `generationDateAndTime` for a `SOURCE_DATE_EPOCH` value (seconds since 1970, UTC), as
/// the `YYYY-MM-DDThh:mm:ssZ` form of xs:dateTime; `None` for anything else.
pub fn date_time_of_epoch(epoch: &str) -> Option<String> {
    let seconds: i64 = epoch.trim().parse().ok().filter(|s| *s >= 0)?;
    let (days, rest) = (seconds.div_euclid(86_400), seconds.rem_euclid(86_400));
    // Civil date of a day count (Howard Hinnant's days_from_civil, inverted).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    Some(format!("{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z", rest / 3600, rest % 3600 / 60, rest % 60))
}

/// Writes `<out_dir>/<modelIdentifier>.fmu` of FMI version `version` with every library
/// given, at most one per platform, in platform order.
pub fn write_fmu(info: &ModelInfo, version: FmiVersion, paths: &[&Path], out_dir: &Path) -> Result<PathBuf, String> {
    info.check()?;
    let mut libraries = paths.iter().map(|path| Library::read(path)).collect::<Result<Vec<_>, _>>()?;
    if libraries.is_empty() {
        return Err("no library to pack".to_string());
    }
    // The library compares the importer's token with the one its build script computed
    // from the same declaration; a library built from other sources would refuse every
    // importer.
    let (token_name, token) = version.token(info);
    if let Some((library, path)) = libraries.iter().zip(paths).find(|(l, _)| !contains(&l.bytes, token.as_bytes())) {
        return Err(format!(
            "{} ({}) was not built from this model: it does not hold the {token_name} {token} of this description; build the library and the packer from the same sources",
            path.display(),
            library.info.platform
        ));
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
    let mut entries = vec![("modelDescription.xml".to_string(), version.model_description_xml(info).into_bytes())];
    entries.extend(libraries.into_iter().map(|library| (library.entry_name(info, version), library.bytes)));
    entries.push(("documentation/index.html".to_string(), documentation_html(info, version, &platforms).into_bytes()));
    for (file, text) in info.publisher.license_files {
        entries.push((format!("documentation/{file}"), text.as_bytes().to_vec()));
    }
    for (name, bytes) in entries {
        zip.start_file(name.as_str(), options).map_err(|e| format!("zip {name}: {e}"))?;
        zip.write_all(&bytes).map_err(|e| format!("zip {name}: {e}"))?;
    }
    zip.finish().map_err(|e| format!("zip {}: {e}", path.display()))?;
    Ok(path)
}

fn contains(haystack: &[u8], needle: &[u8]) -> bool {
    haystack.windows(needle.len()).any(|window| window == needle)
}

/// Entry point for each FMU crate's `pack` binary: `pack [--fmi-version 2|3] <library>...
/// <out dir>`, one library per platform (an ELF .so for linux64, a PE .dll for win64, told
/// apart by their headers, not their names); FMI 2.0 unless `--fmi-version 3`.
pub fn pack_main(info: &ModelInfo) -> std::process::ExitCode {
    let mut args: Vec<String> = std::env::args().collect();
    let program = args.remove(0);
    let mut version = FmiVersion::Fmi2;
    if args.first().map(String::as_str) == Some("--fmi-version") {
        version = match args.get(1).map(String::as_str) {
            Some("2") => FmiVersion::Fmi2,
            Some("3") => FmiVersion::Fmi3,
            other => {
                eprintln!("error: --fmi-version {} (2 or 3)", other.unwrap_or("(missing)"));
                return std::process::ExitCode::from(2);
            }
        };
        args.drain(..2);
    }
    if args.len() < 2 {
        eprintln!(
            "usage: {program} [--fmi-version 2|3] <library .so | .dll>... <output directory>   (libraries of {})",
            info.model_identifier
        );
        return std::process::ExitCode::from(2);
    }
    let (out_dir, libraries) = args.split_last().expect("at least two arguments");
    let libraries: Vec<&Path> = libraries.iter().map(Path::new).collect();
    let mut info = info.clone();
    match std::env::var("SOURCE_DATE_EPOCH") {
        Ok(epoch) => match date_time_of_epoch(&epoch) {
            Some(date) => info.generation_date_and_time = Some(date),
            None => {
                eprintln!("error: SOURCE_DATE_EPOCH = {epoch:?} is not a number of seconds since 1970");
                return std::process::ExitCode::from(2);
            }
        },
        Err(_) => eprintln!("note: SOURCE_DATE_EPOCH is not set; the description has no generationDateAndTime"),
    }
    match write_fmu(&info, version, &libraries, Path::new(out_dir)) {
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
