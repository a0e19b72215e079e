//! Which FMI 2.0 platform a built FMU library is for and what it needs from the machine
//! that loads it, read from the file's own headers (ELF for linux64, PE for win64). The
//! packer files each library under the folder its header names and the documentation
//! states the requirements the library really has, so neither can be wrong about a binary.
//!
//! Read from ELF: the shared libraries it loads (`DT_NEEDED`) and the highest `GLIBC_x.y`
//! symbol version it imports (`.gnu.version_r`), which is the oldest glibc that can load it.
//! Read from PE: the DLLs it imports; every one must be part of Windows, so that no MinGW
//! or Visual C++ runtime has to be installed next to the FMU.

use std::fmt;

/// An FMI 2.0 platform folder under `binaries/` (FMI 2.0 section 2.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Platform {
    Linux64,
    Win64,
}

impl Platform {
    pub fn folder(self) -> &'static str {
        match self {
            Platform::Linux64 => "linux64",
            Platform::Win64 => "win64",
        }
    }

    /// The file name extension FMI 2.0 prescribes for the platform's shared library.
    pub fn extension(self) -> &'static str {
        match self {
            Platform::Linux64 => "so",
            Platform::Win64 => "dll",
        }
    }
}

impl fmt::Display for Platform {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.folder())
    }
}

/// What a library's headers say about it.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LibraryInfo {
    pub platform: Platform,
    /// Shared libraries (ELF `DT_NEEDED`) or DLLs (PE import table) it loads, in file order.
    pub loads: Vec<String>,
    /// linux64: the highest `GLIBC_major.minor` symbol version it imports.
    pub glibc: Option<(u32, u32)>,
}

const RUST_STD_MINIMUM_GLIBC: (u32, u32) = (2, 17);

/// DLLs that every Windows 10 or later installation has (or resolves through its API set
/// schema, `api-ms-win-*`); a win64 FMU library may import nothing else.
const WINDOWS_SYSTEM_DLLS: &[&str] = &[
    "advapi32.dll",
    "bcrypt.dll",
    "bcryptprimitives.dll",
    "kernel32.dll",
    "msvcrt.dll",
    "ntdll.dll",
    "ole32.dll",
    "shell32.dll",
    "user32.dll",
    "userenv.dll",
    "ws2_32.dll",
];

impl LibraryInfo {
    /// Reads a library's headers; refuses anything that is not an x86-64 ELF shared
    /// object or an x86-64 PE DLL importing only Windows' own DLLs.
    pub fn read(bytes: &[u8]) -> Result<LibraryInfo, String> {
        if bytes.starts_with(b"\x7fELF") {
            read_elf(bytes)
        } else if bytes.starts_with(b"MZ") {
            read_pe(bytes)
        } else {
            Err("neither an ELF nor a PE file".to_string())
        }
    }

    /// One sentence for the documentation: what a machine needs to load this library.
    pub fn requirement(&self) -> String {
        let loads = self.loads.join(", ");
        match self.platform {
            Platform::Linux64 => {
                // Rust's std supports glibc 2.17 and later (its documented minimum for
                // x86_64-unknown-linux-gnu), so that is the floor whatever the symbols say.
                let glibc = match self.glibc.unwrap_or(RUST_STD_MINIMUM_GLIBC).max(RUST_STD_MINIMUM_GLIBC) {
                    (2, 17) => "glibc 2.17 or later (the manylinux2014 baseline: RHEL/CentOS 7, Ubuntu 14.04, \
                                Debian 8, SLES 12 and every later release)"
                        .to_string(),
                    (major, minor) => format!("glibc {major}.{minor} or later"),
                };
                format!("Linux on x86-64 with {glibc}; it loads {loads}.")
            }
            Platform::Win64 => {
                // Rust's std supports Windows 10 and later for x86_64-pc-windows-gnu (since
                // Rust 1.78), whatever the imports say; ProcessPrng is one visible sign.
                let windows = if self.imports("bcryptprimitives.dll") {
                    "Windows 10 or later on x86-64 (the minimum of Rust's standard library, which imports \
                     ProcessPrng from bcryptprimitives.dll, a DLL Windows has from version 10 on)"
                } else {
                    "Windows 10 or later on x86-64 (the minimum of Rust's standard library)"
                };
                format!("{windows}; it imports only DLLs of Windows itself ({loads}), no compiler runtime.")
            }
        }
    }

    fn imports(&self, dll: &str) -> bool {
        self.loads.iter().any(|name| name.eq_ignore_ascii_case(dll))
    }
}

fn field<const N: usize>(bytes: &[u8], offset: usize) -> Result<[u8; N], String> {
    offset
        .checked_add(N)
        .and_then(|end| bytes.get(offset..end))
        .map(|s| s.try_into().expect("slice of length N"))
        .ok_or_else(|| format!("truncated file: {N} bytes at offset {offset} are past its end"))
}

fn u16_at(bytes: &[u8], offset: usize) -> Result<usize, String> {
    Ok(u16::from_le_bytes(field(bytes, offset)?) as usize)
}

fn u32_at(bytes: &[u8], offset: usize) -> Result<usize, String> {
    Ok(u32::from_le_bytes(field(bytes, offset)?) as usize)
}

fn u64_at(bytes: &[u8], offset: usize) -> Result<usize, String> {
    usize::try_from(u64::from_le_bytes(field(bytes, offset)?)).map_err(|_| "offset overflows usize".to_string())
}

/// The NUL-terminated string at `offset`.
fn c_string(bytes: &[u8], offset: usize) -> Result<String, String> {
    let tail = bytes.get(offset..).ok_or_else(|| format!("string offset {offset} is past the end"))?;
    let end = tail.iter().position(|&b| b == 0).ok_or("unterminated string")?;
    String::from_utf8(tail[..end].to_vec()).map_err(|_| format!("string at offset {offset} is not UTF-8"))
}

/// ELF64 little-endian section header fields (System V gABI, "Sections").
struct Section {
    kind: usize,
    offset: usize,
    size: usize,
    link: usize,
    info: usize,
}

const ELF_SHARED_OBJECT: usize = 3;
const ELF_MACHINE_X86_64: usize = 0x3e;
const SECTION_DYNAMIC: usize = 6;
const SECTION_GNU_VERNEED: usize = 0x6fff_fffe;
const DYNAMIC_NEEDED: usize = 1;

fn read_elf(bytes: &[u8]) -> Result<LibraryInfo, String> {
    let [class, data]: [u8; 2] = field(bytes, 4)?;
    if class != 2 || data != 1 {
        return Err("ELF file is not 64-bit little-endian".to_string());
    }
    if u16_at(bytes, 16)? != ELF_SHARED_OBJECT {
        return Err("ELF file is not a shared object".to_string());
    }
    if u16_at(bytes, 18)? != ELF_MACHINE_X86_64 {
        return Err("ELF shared object is not for x86-64 (FMI 2.0 linux64)".to_string());
    }
    let (table, entry_size, count) = (u64_at(bytes, 0x28)?, u16_at(bytes, 0x3a)?, u16_at(bytes, 0x3c)?);
    let sections = (0..count)
        .map(|i| {
            let at = table.saturating_add(i * entry_size);
            Ok(Section {
                kind: u32_at(bytes, at + 4)?,
                offset: u64_at(bytes, at + 24)?,
                size: u64_at(bytes, at + 32)?,
                link: u32_at(bytes, at + 40)?,
                info: u32_at(bytes, at + 44)?,
            })
        })
        .collect::<Result<Vec<_>, String>>()?;
    let strings_of = |s: &Section| sections.get(s.link).map(|t| t.offset).ok_or("bad string table link");

    let mut loads = Vec::new();
    for dynamic in sections.iter().filter(|s| s.kind == SECTION_DYNAMIC) {
        let strings = strings_of(dynamic)?;
        for at in (dynamic.offset..dynamic.offset.saturating_add(dynamic.size)).step_by(16) {
            match u64_at(bytes, at)? {
                0 => break,
                DYNAMIC_NEEDED => loads.push(c_string(bytes, strings + u64_at(bytes, at + 8)?)?),
                _ => {}
            }
        }
    }

    // Verneed entries (vn_cnt at 2, vn_aux at 8, vn_next at 12), each with vn_cnt Vernaux
    // entries (vna_name at 8, vna_next at 12), all offsets relative to their entry.
    let mut glibc = None;
    for verneed in sections.iter().filter(|s| s.kind == SECTION_GNU_VERNEED) {
        let strings = strings_of(verneed)?;
        let mut need = verneed.offset;
        for _ in 0..verneed.info {
            let mut aux = need.saturating_add(u32_at(bytes, need + 8)?);
            for _ in 0..u16_at(bytes, need + 2)? {
                let name = c_string(bytes, strings + u32_at(bytes, aux + 8)?)?;
                if let Some(version) = glibc_version(&name) {
                    glibc = glibc.max(Some(version));
                }
                aux = aux.saturating_add(u32_at(bytes, aux + 12)?);
            }
            need = need.saturating_add(u32_at(bytes, need + 12)?);
        }
    }
    Ok(LibraryInfo { platform: Platform::Linux64, loads, glibc })
}

/// `GLIBC_2.17` -> (2, 17); `GLIBC_PRIVATE` and other names -> None.
fn glibc_version(name: &str) -> Option<(u32, u32)> {
    let mut parts = name.strip_prefix("GLIBC_")?.split('.');
    let major = parts.next()?.parse().ok()?;
    let minor = parts.next().map_or(Some(0), |m| m.parse().ok())?;
    Some((major, minor))
}

const PE_MACHINE_X86_64: usize = 0x8664;
const PE_CHARACTERISTIC_DLL: usize = 0x2000;
const PE32_PLUS: usize = 0x20b;

fn read_pe(bytes: &[u8]) -> Result<LibraryInfo, String> {
    // PE/COFF: the "PE\0\0" signature at e_lfanew, then the COFF header (machine at 0,
    // section count at 2, optional header size at 16, characteristics at 18) and the
    // PE32+ optional header (data directory count at 108, directories from 112 on).
    let pe = u32_at(bytes, 0x3c)?;
    if field::<4>(bytes, pe)? != *b"PE\0\0" {
        return Err("MZ file without a PE signature".to_string());
    }
    let coff = pe + 4;
    if u16_at(bytes, coff)? != PE_MACHINE_X86_64 {
        return Err("PE file is not for x86-64 (FMI 2.0 win64)".to_string());
    }
    if u16_at(bytes, coff + 18)? & PE_CHARACTERISTIC_DLL == 0 {
        return Err("PE file is not a DLL".to_string());
    }
    let optional = coff + 20;
    if u16_at(bytes, optional)? != PE32_PLUS {
        return Err("PE file has no PE32+ optional header".to_string());
    }
    let section_table = optional + u16_at(bytes, coff + 16)?;
    let sections = (0..u16_at(bytes, coff + 2)?)
        .map(|i| {
            let at = section_table + 40 * i;
            let (virtual_size, address) = (u32_at(bytes, at + 8)?, u32_at(bytes, at + 12)?);
            let (raw_size, raw_offset) = (u32_at(bytes, at + 16)?, u32_at(bytes, at + 20)?);
            Ok((address, virtual_size.max(raw_size), raw_offset))
        })
        .collect::<Result<Vec<_>, String>>()?;
    let file_offset = |rva: usize| {
        sections
            .iter()
            .find(|&&(address, size, _)| (address..address.saturating_add(size)).contains(&rva))
            .map(|&(address, _, raw)| rva - address + raw)
            .ok_or_else(|| format!("address {rva:#x} is in no section"))
    };

    let mut loads = Vec::new();
    if u32_at(bytes, optional + 108)? > 1 {
        let import_table = u32_at(bytes, optional + 112 + 8)?;
        if import_table != 0 {
            // IMAGE_IMPORT_DESCRIPTOR: 20 bytes each, the DLL name's address at 12, ended
            // by an all-zero descriptor.
            let mut at = file_offset(import_table)?;
            while field::<20>(bytes, at)? != [0; 20] {
                loads.push(c_string(bytes, file_offset(u32_at(bytes, at + 12)?)?)?);
                at += 20;
            }
        }
    }
    let foreign: Vec<&str> = loads
        .iter()
        .map(String::as_str)
        .filter(|dll| {
            let lower = dll.to_ascii_lowercase();
            !(WINDOWS_SYSTEM_DLLS.contains(&lower.as_str()) || lower.starts_with("api-ms-win-"))
        })
        .collect();
    if !foreign.is_empty() {
        return Err(format!(
            "the DLL imports {} which Windows does not have; link the compiler runtime statically",
            foreign.join(", ")
        ));
    }
    Ok(LibraryInfo { platform: Platform::Win64, loads, glibc: None })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A minimal PE32+ DLL image: headers, one section holding an import table for `dlls`.
    fn pe_dll(dlls: &[&str]) -> Vec<u8> {
        let mut image = vec![0u8; 0x400];
        image[..2].copy_from_slice(b"MZ");
        image[0x3c..0x40].copy_from_slice(&0x80u32.to_le_bytes());
        image[0x80..0x84].copy_from_slice(b"PE\0\0");
        let coff = 0x84;
        image[coff..coff + 2].copy_from_slice(&0x8664u16.to_le_bytes());
        image[coff + 2..coff + 4].copy_from_slice(&1u16.to_le_bytes());
        image[coff + 16..coff + 18].copy_from_slice(&240u16.to_le_bytes());
        image[coff + 18..coff + 20].copy_from_slice(&0x2022u16.to_le_bytes());
        let optional = coff + 20;
        image[optional..optional + 2].copy_from_slice(&0x20bu16.to_le_bytes());
        image[optional + 108..optional + 112].copy_from_slice(&16u32.to_le_bytes());
        // Import directory at RVA 0x1000, in the section mapped from file offset 0x200.
        image[optional + 120..optional + 124].copy_from_slice(&0x1000u32.to_le_bytes());
        let section = optional + 240;
        image[section..section + 5].copy_from_slice(b".idat");
        image[section + 8..section + 12].copy_from_slice(&0x200u32.to_le_bytes());
        image[section + 12..section + 16].copy_from_slice(&0x1000u32.to_le_bytes());
        image[section + 16..section + 20].copy_from_slice(&0x200u32.to_le_bytes());
        image[section + 20..section + 24].copy_from_slice(&0x200u32.to_le_bytes());
        let mut name_at = 0x100;
        for (i, dll) in dlls.iter().enumerate() {
            let descriptor = 0x200 + 20 * i;
            image[descriptor + 12..descriptor + 16].copy_from_slice(&(0x1000 + name_at as u32).to_le_bytes());
            image[0x200 + name_at..0x200 + name_at + dll.len()].copy_from_slice(dll.as_bytes());
            name_at += dll.len() + 1;
        }
        image
    }

    #[test]
    fn pe_imports_are_read_and_name_windows_10() {
        let info = LibraryInfo::read(&pe_dll(&["KERNEL32.dll", "bcryptprimitives.dll"])).unwrap();
        assert_eq!(info.platform, Platform::Win64);
        assert_eq!(info.loads, ["KERNEL32.dll", "bcryptprimitives.dll"]);
        assert!(info.requirement().starts_with("Windows 10 or later"), "{}", info.requirement());
        assert!(info.requirement().contains("ProcessPrng"), "{}", info.requirement());
        let without = LibraryInfo::read(&pe_dll(&["KERNEL32.dll"])).unwrap();
        assert!(without.requirement().starts_with("Windows 10 or later"), "{}", without.requirement());
        assert!(!without.requirement().contains("bcryptprimitives"), "{}", without.requirement());
    }

    #[test]
    fn pe_importing_a_compiler_runtime_is_refused() {
        let err = LibraryInfo::read(&pe_dll(&["KERNEL32.dll", "libwinpthread-1.dll"])).unwrap_err();
        assert!(err.contains("libwinpthread-1.dll"), "{err}");
    }

    #[test]
    fn truncated_or_foreign_files_are_refused() {
        let dll = pe_dll(&["KERNEL32.dll"]);
        assert!(LibraryInfo::read(&dll[..0x90]).is_err());
        assert!(LibraryInfo::read(b"\x7fELF\x01\x01").unwrap_err().contains("64-bit"));
        assert!(LibraryInfo::read(b"#!/bin/sh\n").is_err());
    }

    #[test]
    fn elf_needs_are_read_from_this_test_program() {
        // The test program is an x86-64 PIE, an ELF shared object like an FMU library.
        let info = LibraryInfo::read(&std::fs::read(std::env::current_exe().unwrap()).unwrap()).unwrap();
        assert_eq!(info.platform, Platform::Linux64);
        assert!(info.loads.iter().any(|name| name == "libc.so.6"), "{:?}", info.loads);
        assert!(info.glibc.is_some_and(|version| version >= (2, 2)), "{:?}", info.glibc);
        assert!(info.requirement().starts_with("Linux on x86-64 with glibc"), "{}", info.requirement());
    }

    #[test]
    fn glibc_versions_parse() {
        assert_eq!(glibc_version("GLIBC_2.17"), Some((2, 17)));
        assert_eq!(glibc_version("GLIBC_2.2.5"), Some((2, 2)));
        assert_eq!(glibc_version("GLIBC_PRIVATE"), None);
        assert!(Some((2, 34)) > Some((2, 17)) && Some((2, 17)) > Some((2, 9)));
    }
}
