//! Seeded mutations for the tests that feed a reader hostile bytes (the model-description and
//! SSD readers, the FMU-state reader): a small, fast generator and the edits a damaged or
//! hand-crafted text file shows.

/// SplitMix64: the same sequence for the same seed on every machine.
pub struct Rng(pub u64);

impl Rng {
    #[allow(clippy::should_implement_trait)]
    pub fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A number in `0..n` (0 for `n` = 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

/// Markup that breaks or strains any XML reader, injected by [`mutate_xml`].
pub const XML_SNIPPETS: &[&str] = &[
    "<",
    ">",
    "\"",
    "&amp;",
    "&#0;",
    "&#xFFFFFFFF;",
    "&unknown;",
    "<![CDATA[",
    "]]>",
    "<!--",
    "-->",
    "<?xml version=\"1.0\"?>",
    "\u{0}",
    "\u{FFFD}",
    "\u{FEFF}",
    "<!DOCTYPE x [<!ENTITY a \"aaaa\">]>",
];

/// XML `text` after one to five edits: a flipped bit, a cut, a deleted span (up to 200 bytes),
/// a duplicated span (up to 400) put elsewhere, or a snippet injected, one of [`XML_SNIPPETS`]
/// or of the format's own `snippets`.
pub fn mutate_xml(rng: &mut Rng, text: &[u8], snippets: &[&str]) -> Vec<u8> {
    let mut b = text.to_vec();
    for _ in 0..1 + rng.below(5) {
        if b.is_empty() {
            b.push(b'<');
        }
        let i = rng.below(b.len());
        match rng.below(6) {
            0 => b[i] ^= 1 << rng.below(8),
            1 => b.truncate(i),
            2 => {
                let n = rng.below(200).min(b.len() - i);
                b.drain(i..i + n);
            }
            3 => {
                let n = rng.below(400).min(b.len() - i);
                let span = b[i..i + n].to_vec();
                let j = rng.below(b.len());
                b.splice(j..j, span);
            }
            _ => {
                let k = rng.below(XML_SNIPPETS.len() + snippets.len());
                let s = XML_SNIPPETS
                    .get(k)
                    .unwrap_or_else(|| &snippets[k - XML_SNIPPETS.len()]);
                let s = s.as_bytes();
                b.splice(i..i, s.iter().copied());
            }
        }
    }
    b
}
