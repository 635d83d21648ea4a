//! A droplet's random stream: ChaCha8 as `rand_chacha` lays it out (the scene's key, a
//! 64-bit block counter, the droplet's index as the 64-bit stream), so the words are
//! `rand_chacha::ChaCha8Rng`'s to the bit, but made one 64-byte block at a time.
//!
//! `rand_chacha` makes four blocks at once, and a droplet's birth reads under one: every
//! droplet is drawn twice (weighed, then born) from a fresh stream, so three quarters of
//! that work, and of the buffer each droplet carries through its flight, went unused.

use rand_core::block::{BlockRng, Generator};
use rand_core::{Infallible, SeedableRng, TryRng};

/// The words of one ChaCha block.
const BLOCK_WORDS: usize = 16;

/// ChaCha's constant row, "expand 32-byte k".
const SIGMA: [u32; 4] = [0x6170_7865, 0x3320_646e, 0x7962_2d32, 0x6b20_6574];

/// A random stream of a key. Reads as `ChaCha8Rng::from_seed(key)` with `set_stream(stream)`.
#[derive(Clone, Debug)]
pub struct Stream {
    words: BlockRng<Block>,
}

/// Where a stream stands: its key, stream and next block.
#[derive(Clone, Debug, PartialEq, Eq)]
struct Block {
    key: [u32; 8],
    stream: u64,
    counter: u64,
}

impl Stream {
    /// The key a scene's seed expands to (as `ChaCha8Rng::seed_from_u64` expands it), read
    /// once as words: what every droplet's stream shares.
    pub fn key_of(seed: u64) -> [u32; 8] {
        Self::seed_from_u64(seed).words.core.key
    }

    fn key_words(seed: &[u8; 32]) -> [u32; 8] {
        std::array::from_fn(|i| u32::from_le_bytes(seed[4 * i..4 * i + 4].try_into().unwrap()))
    }

    /// Stream `stream` of `key` from its start.
    #[inline]
    pub fn new(key: [u32; 8], stream: u64) -> Self {
        Self { words: BlockRng::new(Block { key, stream, counter: 0 }) }
    }

    /// Another stream of the same key, from its start: a daughter droplet's.
    pub fn restart(&mut self, stream: u64) {
        *self = Self::new(self.words.core.key, stream);
    }
}

/// Equal streams read the same words from here on.
impl PartialEq for Stream {
    fn eq(&self, other: &Self) -> bool {
        self.words.core == other.words.core && self.words.word_offset() == other.words.word_offset()
    }
}

impl SeedableRng for Stream {
    type Seed = [u8; 32];

    fn from_seed(seed: Self::Seed) -> Self {
        Self::new(Self::key_words(&seed), 0)
    }
}

impl TryRng for Stream {
    type Error = Infallible;

    #[inline]
    fn try_next_u32(&mut self) -> Result<u32, Infallible> {
        Ok(self.words.next_word())
    }

    #[inline]
    fn try_next_u64(&mut self) -> Result<u64, Infallible> {
        Ok(self.words.next_u64_from_u32())
    }

    #[inline]
    fn try_fill_bytes(&mut self, bytes: &mut [u8]) -> Result<(), Infallible> {
        self.words.fill_bytes(bytes);
        Ok(())
    }
}

impl Generator for Block {
    type Output = [u32; BLOCK_WORDS];

    /// The block at the counter, which then moves on.
    #[inline]
    fn generate(&mut self, out: &mut [u32; BLOCK_WORDS]) {
        let (k, c, s) = (&self.key, self.counter, self.stream);
        let rows = chacha8([
            SIGMA,
            [k[0], k[1], k[2], k[3]],
            [k[4], k[5], k[6], k[7]],
            [c as u32, (c >> 32) as u32, s as u32, (s >> 32) as u32],
        ]);
        for (r, row) in rows.iter().enumerate() {
            out[4 * r..4 * r + 4].copy_from_slice(row);
        }
        self.counter = self.counter.wrapping_add(1);
    }
}

#[cfg(target_arch = "x86_64")]
use sse2::chacha8;

#[cfg(not(target_arch = "x86_64"))]
use portable::chacha8;

/// The rounds in SSE2, which every x86-64 CPU has: each row of four words in one register,
/// a quarter round on all four columns at once. The compiler left the portable rows scalar,
/// at three times the instructions.
#[cfg(target_arch = "x86_64")]
mod sse2 {
    use safe_arch::{
        add_i32_m128i, bitor_m128i, bitxor_m128i, m128i, shl_imm_u32_m128i, shr_imm_u32_m128i,
        shuffle_ai_f32_all_m128i as turn,
    };

    macro_rules! rotl {
        ($x:expr, $r:literal) => {
            bitor_m128i(shl_imm_u32_m128i::<$r>($x), shr_imm_u32_m128i::<{ 32 - $r }>($x))
        };
    }

    /// ChaCha's eight rounds of the start rows, the start added back.
    #[inline(always)]
    pub(super) fn chacha8(start: [[u32; 4]; 4]) -> [[u32; 4]; 4] {
        let first = start.map(m128i::from);
        let [mut a, mut b, mut c, mut d] = first;
        for _ in 0..4 {
            quarter_rounds(&mut a, &mut b, &mut c, &mut d);
            // Rows b, c, d turned left by 1, 2, 3 lanes: the diagonals become columns.
            (b, c, d) =
                (turn::<0b00_11_10_01>(b), turn::<0b01_00_11_10>(c), turn::<0b10_01_00_11>(d));
            quarter_rounds(&mut a, &mut b, &mut c, &mut d);
            (b, c, d) =
                (turn::<0b10_01_00_11>(b), turn::<0b01_00_11_10>(c), turn::<0b00_11_10_01>(d));
        }
        let rows = [a, b, c, d];
        std::array::from_fn(|r| add_i32_m128i(rows[r], first[r]).into())
    }

    #[inline(always)]
    fn quarter_rounds(a: &mut m128i, b: &mut m128i, c: &mut m128i, d: &mut m128i) {
        *a = add_i32_m128i(*a, *b);
        *d = rotl!(bitxor_m128i(*d, *a), 16);
        *c = add_i32_m128i(*c, *d);
        *b = rotl!(bitxor_m128i(*b, *c), 12);
        *a = add_i32_m128i(*a, *b);
        *d = rotl!(bitxor_m128i(*d, *a), 8);
        *c = add_i32_m128i(*c, *d);
        *b = rotl!(bitxor_m128i(*b, *c), 7);
    }
}

/// The rounds in plain words, for other CPUs (and the tests).
#[cfg(any(test, not(target_arch = "x86_64")))]
mod portable {
    /// ChaCha's eight rounds of the start rows, the start added back.
    pub(super) fn chacha8(start: [[u32; 4]; 4]) -> [[u32; 4]; 4] {
        let mut x = start;
        for _ in 0..4 {
            quarter_rounds(&mut x);
            x = [x[0], turn(x[1], 1), turn(x[2], 2), turn(x[3], 3)];
            quarter_rounds(&mut x);
            x = [x[0], turn(x[1], 3), turn(x[2], 2), turn(x[3], 1)];
        }
        std::array::from_fn(|r| std::array::from_fn(|j| x[r][j].wrapping_add(start[r][j])))
    }

    fn quarter_rounds(x: &mut [[u32; 4]; 4]) {
        let [a, b, c, d] = x;
        for j in 0..4 {
            a[j] = a[j].wrapping_add(b[j]);
            d[j] = (d[j] ^ a[j]).rotate_left(16);
            c[j] = c[j].wrapping_add(d[j]);
            b[j] = (b[j] ^ c[j]).rotate_left(12);
            a[j] = a[j].wrapping_add(b[j]);
            d[j] = (d[j] ^ a[j]).rotate_left(8);
            c[j] = c[j].wrapping_add(d[j]);
            b[j] = (b[j] ^ c[j]).rotate_left(7);
        }
    }

    /// A row turned left by `n` lanes.
    fn turn(row: [u32; 4], n: usize) -> [u32; 4] {
        std::array::from_fn(|j| row[(j + n) % 4])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, RngExt};
    use rand_chacha::ChaCha8Rng;

    /// The same words as `rand_chacha`, read as the births and flights read them: u32s,
    /// u64s across block edges, bytes, floats and normals, over many streams and a restart.
    #[test]
    fn a_stream_reads_as_rand_chachas() {
        let seed: [u8; 32] = std::array::from_fn(|i| (i * 37 + 11) as u8);
        let key = Stream::key_words(&seed);
        for stream in [0, 1, 2, 255, 65_537, u32::MAX as u64 + 3, u64::MAX] {
            let mut theirs = ChaCha8Rng::from_seed(seed);
            theirs.set_stream(stream);
            let mut ours = Stream::new(key, stream);
            // Odd reads shift the u64s across the 16-word blocks and the 64-word buffers.
            for k in 0..400 {
                match k % 5 {
                    0 => assert_eq!(ours.next_u32(), theirs.next_u32()),
                    1 | 2 => assert_eq!(ours.next_u64(), theirs.next_u64()),
                    3 => {
                        let (mut a, mut b) = ([0u8; 11], [0u8; 11]);
                        ours.fill_bytes(&mut a);
                        theirs.fill_bytes(&mut b);
                        assert_eq!(a, b);
                    }
                    _ => {
                        assert_eq!(ours.random::<f64>().to_bits(), theirs.random::<f64>().to_bits())
                    }
                }
            }
            let normal = |r: &mut dyn rand::Rng| r.sample::<f64, _>(rand_distr::StandardNormal);
            assert_eq!(normal(&mut ours).to_bits(), normal(&mut theirs).to_bits());
            ours.restart(stream ^ 5);
            theirs.set_stream(stream ^ 5);
            theirs.set_word_pos(0);
            for _ in 0..40 {
                assert_eq!(ours.next_u64(), theirs.next_u64());
            }
        }
        let theirs = ChaCha8Rng::seed_from_u64(7).get_seed();
        assert_eq!(Stream::key_of(7), Stream::key_words(&theirs));
    }

    fn key_of(seed: u64) -> [u32; 8] {
        Stream::key_of(seed)
    }

    /// The portable rounds give the SSE2 ones' words, which the test above checks.
    #[test]
    fn the_portable_rounds_are_the_same_rounds() {
        let mut x = [[0u32; 4]; 4];
        for k in 0..1000u32 {
            x = std::array::from_fn(|r| {
                std::array::from_fn(|j| {
                    (x[r][j] ^ k.wrapping_mul(0x9E37_79B9)).rotate_left(r as u32 * 4 + j as u32)
                })
            });
            assert_eq!(portable::chacha8(x), chacha8(x));
            x = chacha8(x);
        }
    }

    #[test]
    fn streams_are_equal_where_they_read_alike() {
        let (mut a, mut b) = (Stream::new(key_of(1), 3), Stream::new(key_of(1), 3));
        assert_eq!(a, b);
        a.next_u32();
        assert_ne!(a, b);
        b.next_u32();
        assert_eq!(a, b);
        assert_ne!(Stream::new(key_of(1), 3), Stream::new(key_of(1), 4));
        assert_ne!(Stream::new(key_of(1), 3), Stream::new(key_of(2), 3));
    }
}
