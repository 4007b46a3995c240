//! Images whose load segments would have a sector erased where they hold nothing, or that
//! overlap, are refused before anything is erased.

use object::elf;
use object::write::elf::{FileHeader, ProgramHeader, Writer};
use paw_flash::Image;

/// A 32-bit little-endian ARM ELF with one PT_LOAD segment per `(address, bytes)`.
fn elf_with(segments: &[(u32, Vec<u8>)]) -> std::path::PathBuf {
    let mut buf = Vec::new();
    let mut w = Writer::new(object::Endianness::Little, false, &mut buf);
    w.reserve_file_header();
    w.reserve_program_headers(segments.len() as u32);
    let offsets: Vec<usize> = segments.iter().map(|s| w.reserve(s.1.len(), 4)).collect();
    w.write_file_header(&FileHeader {
        os_abi: 0,
        abi_version: 0,
        e_type: elf::ET_EXEC,
        e_machine: elf::EM_ARM,
        e_entry: 0x0800_0000,
        e_flags: 0,
    })
    .unwrap();
    w.write_align_program_headers();
    for ((addr, data), off) in segments.iter().zip(&offsets) {
        w.write_program_header(&ProgramHeader {
            p_type: elf::PT_LOAD,
            p_flags: elf::PF_R,
            p_offset: *off as u64,
            p_vaddr: u64::from(*addr),
            p_paddr: u64::from(*addr),
            p_filesz: data.len() as u64,
            p_memsz: data.len() as u64,
            p_align: 4,
        });
    }
    for ((_, data), off) in segments.iter().zip(&offsets) {
        w.pad_until(*off);
        w.write(data);
    }
    let name = segments
        .iter()
        .map(|s| format!("{:x}-{}", s.0, s.1.len()))
        .collect::<Vec<_>>()
        .join("_");
    let path = std::env::temp_dir().join(format!("paw-layout-{}-{name}.elf", std::process::id()));
    std::fs::write(&path, buf).unwrap();
    path
}

fn load(segments: &[(u32, Vec<u8>)]) -> Result<Image, String> {
    let path = elf_with(segments);
    let r = Image::load(&path, None).map_err(|e| e.to_string());
    std::fs::remove_file(&path).unwrap();
    r
}

#[test]
fn a_second_segment_starting_inside_a_sector_is_refused_naming_the_bytes_it_would_erase() {
    for second in [0x0802_0100, 0x0800_4002] {
        let e = load(&[(0x0800_0000, vec![1; 256]), (second, vec![2; 16])]).unwrap_err();
        assert!(
            e.contains(&format!(
                "a segment starts at {second:#010x}, inside sector"
            )) && e.contains("nothing written"),
            "{e}"
        );
    }
}

#[test]
fn overlapping_segments_are_refused_before_anything_is_erased() {
    let e = load(&[(0x0800_0000, vec![1; 0x300]), (0x0800_0200, vec![2; 16])]).unwrap_err();
    assert!(e.contains("overlap at 0x08000200..0x08000210"), "{e}");
}

#[test]
fn segments_that_follow_on_or_start_on_a_sector_boundary_load() {
    let i = load(&[
        (0x0800_0000, vec![1; 256]),
        (0x0800_0100, vec![2; 16]),
        // An alignment gap in a sector the image already starts in, as firmware has.
        (0x0800_0114, vec![4; 4]),
        (0x0802_0000, vec![3; 8]),
    ])
    .unwrap();
    assert_eq!(i.len(), 284);
}
