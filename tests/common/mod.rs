//! What the integration tests share.

/// A replica file's text up to its provenance, its last field (the build,
/// threads, host and times: they change from run to run, the rest must
/// not). Panics when the file has none.
pub fn outside_provenance(replica: &[u8]) -> String {
    let text = std::str::from_utf8(replica).expect("a replica file is UTF-8");
    let cut = text
        .find(",\n  \"provenance\": {")
        .expect("a replica file says where it comes from");
    format!("{}\n}}\n", &text[..cut])
}
