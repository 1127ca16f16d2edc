//! NumPy `.npy` (format version 1.0) for little-endian `float64` arrays, written by hand.
//!
//! Layout: the magic `\x93NUMPY`, version bytes `1 0`, a little-endian `u16` header length,
//! then the header dict `{'descr': '<f8', 'fortran_order': False, 'shape': (..), }` padded with
//! spaces and ended by `\n` so that the data starts at a multiple of 64 bytes, then the data in
//! C order.

/// The `.npy` bytes of a C-ordered `float64` array of `shape`.
pub fn encode(shape: &[usize], data: &[f64]) -> Vec<u8> {
    debug_assert_eq!(
        shape.iter().product::<usize>(),
        data.len(),
        "npy shape does not match the data"
    );
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let shape_text = if dims.len() == 1 {
        format!("({},)", dims[0])
    } else {
        format!("({})", dims.join(", "))
    };
    let mut header = format!("{{'descr': '<f8', 'fortran_order': False, 'shape': {shape_text}, }}");
    let unpadded = 10 + header.len() + 1;
    header.push_str(&" ".repeat((64 - unpadded % 64) % 64));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + 8 * data.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for v in data {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out
}

/// Reads back what [`encode`] writes: `(shape, data)`. `None` for anything else.
pub fn decode(bytes: &[u8]) -> Option<(Vec<usize>, Vec<f64>)> {
    if bytes.len() < 10 || &bytes[..8] != b"\x93NUMPY\x01\x00" {
        return None;
    }
    let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let header = std::str::from_utf8(bytes.get(10..10 + hlen)?).ok()?;
    if !header.contains("'descr': '<f8'")
        || !header.contains("'fortran_order': False")
        || !header.ends_with('\n')
    {
        return None;
    }
    let start = header.find("'shape': (")? + "'shape': (".len();
    let end = start + header[start..].find(')')?;
    let shape: Vec<usize> = header[start..end]
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse().ok())
        .collect::<Option<_>>()?;
    let body = &bytes[10 + hlen..];
    if body.len() != 8 * shape.iter().product::<usize>() {
        return None;
    }
    let data = body
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    Some((shape, data))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_alignment() {
        let data: Vec<f64> = (0..30)
            .map(|i| i as f64 * 0.5 - 3.0)
            .chain([f64::NAN, f64::INFINITY])
            .collect();
        let bytes = encode(&[2, 16], &data);
        let hlen = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
        assert_eq!((10 + hlen) % 64, 0);
        let header = std::str::from_utf8(&bytes[10..10 + hlen]).unwrap();
        assert!(
            header.starts_with("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 16), }"),
            "{header}"
        );
        let (shape, back) = decode(&bytes).unwrap();
        assert_eq!(shape, vec![2, 16]);
        assert_eq!(back.len(), data.len());
        for (a, b) in back.iter().zip(&data) {
            assert!(a == b || (a.is_nan() && b.is_nan()));
        }
        assert_eq!(decode(&encode(&[3], &[1.0, 2.0, 3.0])).unwrap().0, vec![3]);
    }
}
