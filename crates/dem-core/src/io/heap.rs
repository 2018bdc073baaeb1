//! A guard in front of every HDF5 file granhet reads: the global heaps (where HDF5
//! keeps variable-length strings: a run's scene, snapshot labels, status) are walked
//! as the library walks them, before the library does.
//!
//! The HDF5 C library bundled by `hdf5-metno-src` 0.10.4 loops forever on one damage
//! of a global heap collection: an object header whose index and size are both 0.
//! `H5HG__cache_heap_deserialize` (src/H5HGcache.c) takes an object of index 0 as the
//! free space and advances by its size, so a size of 0 never advances, where an error
//! is due. Reading any string of that heap then never returns, and the stuck thread
//! holds the library's global lock, so no other HDF5 call of the process returns
//! either. The property test `run_file_readers_survive_corruption` found it (a 4 KiB
//! range zeroed across the heap of a `.part` file). Walking the collections first
//! turns that file into an error naming the byte, which resume treats as any other
//! damaged file (it sets a damaged checkpoint aside and rebuilds a damaged `.part`).
//!
//! The walk finds the collections by their signature (`GCOL`, version 1) in the raw
//! bytes, reading the file once in blocks: linear in the file's size (a format
//! version 3 run file of the paper preset is some 25 MB). Compressed data that
//! happens to contain the signature is walked too; it is reported only if the walk
//! reaches the very condition the library loops on, which random bytes reach with a
//! probability of about 2^-64 per false signature.

use std::fs::File;
use std::io::Read;
use std::os::unix::fs::FileExt;
use std::path::Path;

/// A global heap collection's signature and version (HDF5 file format, III.E).
const SIGNATURE: &[u8; 5] = b"GCOL\x01";
/// Collection header: signature (4), version (1), reserved (3), collection size (8).
const HEADER: usize = 16;
/// Object header: index (2), reference count (2), reserved (4), size (8).
const OBJECT_HEADER: usize = 16;
/// Bytes read at a time while looking for signatures [choice]: 8 MiB.
const BLOCK: usize = 8 << 20;
/// Largest collection walked, bytes [choice]: HDF5 makes collections of 4 KiB, larger
/// only to hold one larger object; a scene is a few KiB. A larger size field is
/// damage the library reports itself (it cannot read past the file's end).
const MAX_COLLECTION: u64 = 64 << 20;

/// Checks the global heap collections of the file at `path`. `Err` names the byte of
/// an object the HDF5 library would loop on.
pub(crate) fn check(path: &Path) -> Result<(), String> {
    let mut file = File::open(path).map_err(|e| e.to_string())?;
    let mut block = vec![0u8; BLOCK + SIGNATURE.len() - 1];
    // Bytes of the block carried over from the previous read (a signature across the
    // boundary).
    let mut kept = 0usize;
    let mut offset = 0u64; // file offset of block[0]
    loop {
        let n = read_full(&mut file, &mut block[kept..]).map_err(|e| e.to_string())?;
        let len = kept + n;
        for at in memchr::memmem::find_iter(&block[..len], SIGNATURE) {
            walk(&file, offset + at as u64)?;
        }
        if n == 0 {
            return Ok(());
        }
        // Keep the last bytes, which may begin a signature.
        kept = (SIGNATURE.len() - 1).min(len);
        block.copy_within(len - kept..len, 0);
        offset += (len - kept) as u64;
    }
}

/// Reads until `buf` is full or the file ends.
fn read_full(file: &mut File, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match file.read(&mut buf[n..])? {
            0 => break,
            k => n += k,
        }
    }
    Ok(n)
}

/// Walks the collection at `at` as `H5HG__cache_heap_deserialize` does. Only the loop
/// is an error here: whatever else is wrong, the library reports itself.
fn walk(file: &File, at: u64) -> Result<(), String> {
    let mut header = [0u8; HEADER];
    if file.read_exact_at(&mut header, at).is_err() {
        return Ok(());
    }
    let size = u64::from_le_bytes(header[8..16].try_into().expect("8 bytes"));
    if !(HEADER as u64..=MAX_COLLECTION).contains(&size) {
        return Ok(());
    }
    let mut heap = vec![0u8; size as usize];
    if file.read_exact_at(&mut heap, at).is_err() {
        return Ok(());
    }
    let mut p = HEADER;
    while p < heap.len() {
        if p + OBJECT_HEADER > heap.len() {
            // Too small for an object: the library takes it as the free space.
            return Ok(());
        }
        let index = u16::from_le_bytes([heap[p], heap[p + 1]]);
        let object = u64::from_le_bytes(heap[p + 8..p + 16].try_into().expect("8 bytes"));
        let need = if index > 0 {
            (OBJECT_HEADER as u64).saturating_add(object.div_ceil(8).saturating_mul(8))
        } else {
            object
        };
        if need == 0 {
            return Err(format!(
                "damaged global heap: the object at byte {} has index 0 and size 0 \
                 (the HDF5 library would never finish reading it)",
                at + p as u64
            ));
        }
        match (p as u64).checked_add(need) {
            Some(next) if next <= heap.len() as u64 => p = next as usize,
            // Past the collection: the library's overflow check reports it.
            _ => return Ok(()),
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn collection(objects: &[(u16, &[u8])], free: Option<u64>) -> Vec<u8> {
        let mut body = Vec::new();
        for (index, data) in objects {
            body.extend_from_slice(&index.to_le_bytes());
            body.extend_from_slice(&1u16.to_le_bytes());
            body.extend_from_slice(&[0; 4]);
            body.extend_from_slice(&(data.len() as u64).to_le_bytes());
            body.extend_from_slice(data);
            body.resize(body.len().div_ceil(8) * 8, 0);
        }
        let free = free.unwrap_or(4096 - HEADER as u64 - body.len() as u64);
        body.extend_from_slice(&0u16.to_le_bytes());
        body.extend_from_slice(&[0; 6]);
        body.extend_from_slice(&free.to_le_bytes());
        let size = 4096u64;
        body.resize(size as usize - HEADER, 0);
        let mut c = b"GCOL\x01\0\0\0".to_vec();
        c.extend_from_slice(&size.to_le_bytes());
        c.extend_from_slice(&body);
        c
    }

    fn file_of(name: &str, bytes: &[u8]) -> std::path::PathBuf {
        let dir = std::env::temp_dir().join(format!("granhet-heap-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p
    }

    #[test]
    fn a_sound_collection_passes_and_a_zero_sized_free_object_is_named() {
        let good = collection(&[(1, b"scene text"), (2, b"label")], None);
        let mut bytes = vec![7u8; 1000];
        bytes.extend_from_slice(&good);
        assert_eq!(check(&file_of("good.h5", &bytes)), Ok(()));
        // The damage the library loops on: the second object's header zeroed.
        let mut bad = bytes.clone();
        let second = 1000 + HEADER + OBJECT_HEADER + 16;
        bad[second..second + OBJECT_HEADER].fill(0);
        let e = check(&file_of("bad.h5", &bad)).unwrap_err();
        assert!(e.contains(&format!("byte {second}")), "{e}");
    }

    #[test]
    fn signatures_across_block_boundaries_and_false_ones_are_handled() {
        // A damaged collection straddling the first block's end.
        let mut bad = collection(&[(1, b"x")], None);
        bad[HEADER..HEADER + OBJECT_HEADER].fill(0);
        let mut bytes = vec![0u8; BLOCK + 2];
        bytes.extend_from_slice(&bad);
        assert!(check(&file_of("straddle.h5", &bytes)).is_err());
        // A signature with a nonsense size, or cut by the file's end, is left to the
        // library.
        let mut junk = b"GCOL\x01\0\0\0".to_vec();
        junk.extend_from_slice(&u64::MAX.to_le_bytes());
        junk.extend_from_slice(b"GCOL\x01\0\0");
        assert_eq!(check(&file_of("junk.h5", &junk)), Ok(()));
        assert_eq!(check(&file_of("empty.h5", b"")), Ok(()));
    }
}
