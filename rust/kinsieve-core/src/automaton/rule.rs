//! Swap rules: which ordered pairs of species may swap across a bond, with what probability, and
//! how a swap moves their bits.
//!
//! A lattice of S species (0 = smallest) stores S − 1 bit planes per row, *cumulatively*: bit
//! `s` of a site is 1 when its species index is at most `s`. A site is species `s` where plane
//! `s` is 1 and plane `s − 1` is 0 (plane −1 reads as all zeros and plane S − 1 as all ones), so
//! the lanes of a bond holding a given ordered pair are two ANDs of plane words, and "the upper
//! one is smaller" is `up_s & !down_s` for some plane. Two species need one plane, 1 = small,
//! exactly the binary lattice; the largest species is all zeros, which is what padding lanes hold.
//!
//! The kernels are generic over [`SwapRule`] and monomorphised for each rule: for every bond
//! that can swap, the rule offers the candidate lanes of each ordered pair together with the
//! pair's threshold, the kernel draws each pair's Bernoulli mask, and the rule exchanges the
//! bits of the lanes that swap in every plane. The binary rule ([`Binary`]) offers one pair,
//! `up & !down`, with the bond's threshold, and swaps by flipping both rows: the thesis's rule
//! at no extra cost. [`Mixture`] is the rule of several sizes with remixing; binary runs with
//! remixing run it with two species ([`Mixture::remixing_pair`]), and it is the basis of
//! mixture runs.

use crate::bernoulli::Threshold;
use crate::error::{short, Error, Result};
use crate::sieve::Sieve;
use crate::simd::Lanes;

/// Most species a lattice may hold (bit planes per row: one fewer).
pub const MAX_SPECIES: usize = 8;

/// Marks a bond whose swaps nobody counts.
const UNWATCHED: u32 = u32::MAX;

/// What every rule keeps per bond that can swap: where it is and where its swaps are tallied.
pub trait RuleBond: Sync + Send {
    /// Bond index: joins rows `row()` and `row() + 1`.
    fn row(&self) -> usize;
    /// Slot of this bond among the watched bonds, if it is watched.
    fn watch_slot(&self) -> Option<usize>;
}

/// A kernel's part of a half-step: its random streams and its tallies. Methods, not closures,
/// so that they inline into a lockstep kernel compiled for its CPU features.
pub trait Decisions<B, V> {
    /// The lanes of `candidates` (every one holding the same ordered pair of species across
    /// `bond`) that swap, each independently with probability `threshold`.
    fn decide(&mut self, bond: &B, threshold: &Threshold, candidates: V) -> V;
    /// See the lanes that swapped across `bond` (not empty).
    fn swapped(&mut self, bond: &B, swap: V);
    /// The row counts to keep up to date through the swaps, when the kernel keeps them (see
    /// [`half_step_rule`](super::half_step::half_step_rule)): `planes × height`, laid out as
    /// [`Lattice::row_counts`](crate::lattice::Lattice::row_counts).
    #[inline(always)]
    fn running_counts(&mut self) -> Option<&mut [u64]> {
        None
    }
}

/// What a rule's offers at one bond came to.
#[derive(Debug, Clone, Copy)]
pub struct Offers<V> {
    /// Lanes that held a pair that may swap.
    pub candidates: V,
    /// Lanes that swap.
    pub swap: V,
}

/// A swap rule over bit-plane rows (see the module notes).
///
/// A bond's *window* is the words of its two rows as stored for `V::WIDTH` column words side by
/// side: item `k` (the `V::WIDTH` words from `k * V::WIDTH`) is plane `k` of the lower row for
/// `k < planes` and plane `k − planes` of the upper row after that.
pub trait SwapRule: Sync {
    /// What the rule knows about one bond that can swap.
    type Bond: RuleBond;

    /// Bit planes per row.
    fn planes(&self) -> usize;

    /// Offer every ordered pair of species that may swap across `bond` and occupies some lane
    /// of `window` to `decisions`, in a fixed order, with those lanes and the pair's threshold.
    /// Candidate masks of different pairs are disjoint (a lane holds one pair).
    fn offer_pairs<V: Lanes, D: Decisions<Self::Bond, V>>(
        &self,
        bond: &Self::Bond,
        window: &[u64],
        decisions: &mut D,
    ) -> Offers<V>;

    /// Exchange the two rows' sites in the lanes of `swap` (a union of offered candidates).
    fn exchange<V: Lanes>(&self, window: &mut [u64], swap: V);

    /// What [`SwapRule::exchange`] of `swap` on `window` will add to the lower row's count of
    /// plane `plane` (sites whose species is at most `plane`), which the upper row loses: the
    /// lanes of `swap` where only the upper row has a one in that plane, less those where only
    /// the lower row has one.
    fn lower_gain<V: Lanes>(&self, window: &[u64], swap: V, plane: usize) -> i64;
}

/// Item `k` of a window.
#[inline(always)]
fn item<V: Lanes>(window: &[u64], k: usize) -> V {
    V::load(&window[k * V::WIDTH..])
}

/// Write item `k` of a window.
#[inline(always)]
fn set_item<V: Lanes>(window: &mut [u64], k: usize, value: V) {
    value.store(&mut window[k * V::WIDTH..]);
}

/// The watch slot of `bond` among `watched`, or [`UNWATCHED`].
fn watch_slot_of(bond: usize, watched: &[usize]) -> u32 {
    watched
        .iter()
        .position(|&w| w == bond)
        .map_or(UNWATCHED, |slot| slot as u32)
}

/// A bond of the binary rule: its index, its probability, and where its swaps are tallied.
#[derive(Debug, Clone, Copy)]
pub struct ActiveBond {
    /// Bond index: joins rows `bond` and `bond + 1`.
    pub bond: u32,
    /// The bond's swap probability.
    pub threshold: Threshold,
    /// Slot of this bond among the watched bonds, or `u32::MAX`.
    watch: u32,
}

impl ActiveBond {
    /// Slot of this bond among the watched bonds, if it is watched.
    pub fn watch_slot(&self) -> Option<usize> {
        slot(self.watch)
    }
}

/// A stored watch slot as an option.
#[inline(always)]
fn slot(watch: u32) -> Option<usize> {
    (watch != UNWATCHED).then_some(watch as usize)
}

impl RuleBond for ActiveBond {
    #[inline(always)]
    fn row(&self) -> usize {
        self.bond as usize
    }
    #[inline(always)]
    fn watch_slot(&self) -> Option<usize> {
        ActiveBond::watch_slot(self)
    }
}

/// The bonds with p > 0 of each parity, in ascending order.
pub fn active_bonds(probabilities: &[f64], watched: &[usize]) -> [Vec<ActiveBond>; 2] {
    let mut by_parity = [Vec::new(), Vec::new()];
    for (bond, &p) in probabilities.iter().enumerate() {
        let threshold = Threshold::new(p);
        if threshold.is_never() {
            continue;
        }
        by_parity[bond % 2].push(ActiveBond {
            bond: bond as u32,
            threshold,
            watch: watch_slot_of(bond, watched),
        });
    }
    by_parity
}

/// The thesis's rule: a small particle above a large one swaps with the bond's probability.
#[derive(Debug, Clone, Copy, Default)]
pub struct Binary;

impl SwapRule for Binary {
    type Bond = ActiveBond;

    #[inline(always)]
    fn planes(&self) -> usize {
        1
    }

    #[inline(always)]
    fn offer_pairs<V: Lanes, D: Decisions<ActiveBond, V>>(
        &self,
        bond: &ActiveBond,
        window: &[u64],
        decisions: &mut D,
    ) -> Offers<V> {
        let (down, up): (V, V) = (item(window, 0), item(window, 1));
        let candidates = up.and_not(down);
        let swap = if candidates.is_zero() {
            candidates
        } else {
            decisions
                .decide(bond, &bond.threshold, candidates)
                .and(candidates)
        };
        Offers { candidates, swap }
    }

    #[inline(always)]
    fn exchange<V: Lanes>(&self, window: &mut [u64], swap: V) {
        // every swapping lane holds small above large: flipping both rows exchanges them
        let (down, up): (V, V) = (item(window, 0), item(window, 1));
        set_item(window, 0, down.xor(swap));
        set_item(window, 1, up.xor(swap));
    }

    #[inline(always)]
    fn lower_gain<V: Lanes>(&self, _: &[u64], swap: V, _: usize) -> i64 {
        // every swapping lane moves a small particle down
        swap.count_ones() as i64
    }
}

/// One ordered pair of species across a bond and its swap probability.
#[derive(Debug, Clone, Copy)]
struct Pair {
    upper: u8,
    lower: u8,
    threshold: Threshold,
}

/// A bond of the mixture rule: every ordered pair that may swap there.
#[derive(Debug, Clone)]
pub struct MixtureBond {
    bond: u32,
    watch: u32,
    pairs: Vec<Pair>,
}

impl RuleBond for MixtureBond {
    #[inline(always)]
    fn row(&self) -> usize {
        self.bond as usize
    }
    #[inline(always)]
    fn watch_slot(&self) -> Option<usize> {
        slot(self.watch)
    }
}

/// The rule of S sizes with remixing (the basis of mixture runs): on a bond with probability
/// f, species u above species l swaps with probability f · sieve[u, l] + q when u < l (the
/// smaller on top) and with probability q when u > l.
#[derive(Debug, Clone, PartialEq)]
pub struct Mixture {
    sieve: Sieve,
    remix: f64,
}

impl Mixture {
    /// The rule of `sieve.species()` sizes (2 to [`MAX_SPECIES`]) with remixing `remix` in
    /// [0, 1].
    pub fn new(sieve: Sieve, remix: f64) -> Result<Mixture> {
        let species = sieve.species();
        if species > MAX_SPECIES {
            return Err(Error::invalid(
                "fractions",
                format!("a mixture needs 2 to {MAX_SPECIES} species, got {species}"),
            ));
        }
        if !(remix.is_finite() && (0.0..=1.0).contains(&remix)) {
            return Err(Error::invalid(
                "remix",
                format!("must lie in [0, 1], got {}", short(remix)),
            ));
        }
        Ok(Mixture { sieve, remix })
    }

    /// The rule of a binary run with remixing `remix` (checked as [`Mixture::new`] checks it):
    /// None for `remix` 0, which is the thesis's rule ([`Binary`], bit for bit the same draws
    /// and cheaper), else two species with sieve 1.
    pub fn remixing_pair(remix: f64) -> Result<Option<Mixture>> {
        let rule = Mixture::new(Sieve::ones(2)?, remix)?;
        Ok((remix != 0.0).then_some(rule))
    }

    /// Number of species.
    #[inline]
    pub fn species(&self) -> usize {
        self.sieve.species()
    }

    /// The sieve.
    pub fn sieve(&self) -> &Sieve {
        &self.sieve
    }

    /// The remixing probability q.
    pub fn remix(&self) -> f64 {
        self.remix
    }

    /// Refuse bond probabilities f at which some pair would swap with probability above 1.
    pub fn check_probabilities(&self, probabilities: &[f64]) -> Result<()> {
        self.bonds(probabilities, &[]).map(|_| ())
    }

    /// The bonds of each parity at which some pair may swap, ascending, given the bond
    /// probabilities f (already checked to lie in [0, 1]). Refused where f · sieve + q > 1.
    pub fn bonds(&self, probabilities: &[f64], watched: &[usize]) -> Result<[Vec<MixtureBond>; 2]> {
        let mut by_parity = [Vec::new(), Vec::new()];
        for (bond, &f) in probabilities.iter().enumerate() {
            let pairs = self.pairs_at(bond, f)?;
            if pairs.is_empty() {
                continue;
            }
            by_parity[bond % 2].push(MixtureBond {
                bond: bond as u32,
                watch: watch_slot_of(bond, watched),
                pairs,
            });
        }
        Ok(by_parity)
    }

    /// The pairs that may swap at a bond of probability `f`, upper species first, then lower.
    fn pairs_at(&self, bond: usize, f: f64) -> Result<Vec<Pair>> {
        let s = self.species();
        let mut pairs = Vec::new();
        for upper in 0..s {
            for lower in (0..s).filter(|&l| l != upper) {
                let p = if upper < lower {
                    f * self.sieve.get(upper, lower) + self.remix
                } else {
                    self.remix
                };
                if p > 1.0 {
                    return Err(Error::invalid(
                        "remix",
                        format!(
                            "at bond {bond} species {upper} above {lower} would swap with \
                             probability f · sieve + remix = {} > 1; lower remix, the sieve or f \
                             (profile, k)",
                            short(p)
                        ),
                    ));
                }
                let threshold = Threshold::new(p);
                if !threshold.is_never() {
                    pairs.push(Pair {
                        upper: upper as u8,
                        lower: lower as u8,
                        threshold,
                    });
                }
            }
        }
        Ok(pairs)
    }

    /// The lanes of each species in one row, from its planes (items `first..first + planes`).
    #[inline(always)]
    fn species_lanes<V: Lanes>(&self, window: &[u64], first: usize) -> [V; MAX_SPECIES] {
        let planes = self.species() - 1;
        let mut lanes = [V::zero(); MAX_SPECIES];
        let mut below = V::zero();
        for (s, lane) in lanes.iter_mut().enumerate().take(planes) {
            let plane: V = item(window, first + s);
            *lane = plane.and_not(below);
            below = plane;
        }
        lanes[planes] = V::splat(u64::MAX).and_not(below);
        lanes
    }
}

impl SwapRule for Mixture {
    type Bond = MixtureBond;

    #[inline(always)]
    fn planes(&self) -> usize {
        self.species() - 1
    }

    #[inline(always)]
    fn offer_pairs<V: Lanes, D: Decisions<MixtureBond, V>>(
        &self,
        bond: &MixtureBond,
        window: &[u64],
        decisions: &mut D,
    ) -> Offers<V> {
        let down: [V; MAX_SPECIES] = self.species_lanes(window, 0);
        let up: [V; MAX_SPECIES] = self.species_lanes(window, self.planes());
        let mut offers = Offers {
            candidates: V::zero(),
            swap: V::zero(),
        };
        for pair in &bond.pairs {
            let candidates = up[pair.upper as usize].and(down[pair.lower as usize]);
            if !candidates.is_zero() {
                let swap = decisions.decide(bond, &pair.threshold, candidates);
                offers.candidates = offers.candidates.or(candidates);
                offers.swap = offers.swap.or(swap.and(candidates));
            }
        }
        offers
    }

    #[inline(always)]
    fn exchange<V: Lanes>(&self, window: &mut [u64], swap: V) {
        let planes = self.planes();
        for p in 0..planes {
            let (down, up): (V, V) = (item(window, p), item(window, planes + p));
            let differ = down.xor(up).and(swap);
            set_item(window, p, down.xor(differ));
            set_item(window, planes + p, up.xor(differ));
        }
    }

    #[inline(always)]
    fn lower_gain<V: Lanes>(&self, window: &[u64], swap: V, plane: usize) -> i64 {
        let (down, up): (V, V) = (item(window, plane), item(window, self.planes() + plane));
        let comes_down = up.and_not(down).and(swap).count_ones();
        let goes_up = down.and_not(up).and(swap).count_ones();
        comes_down as i64 - goes_up as i64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Records every offer and lets every candidate swap.
    #[derive(Default)]
    struct Record(Vec<(f64, u64)>);

    impl Decisions<MixtureBond, u64> for Record {
        fn decide(&mut self, _: &MixtureBond, threshold: &Threshold, candidates: u64) -> u64 {
            self.0.push((threshold.probability(), candidates));
            candidates
        }
        fn swapped(&mut self, _: &MixtureBond, _: u64) {}
    }

    /// Species of the `lane` of the row whose planes are `planes`.
    fn species_of(planes: &[u64], lane: u32) -> usize {
        planes.len() - planes.iter().filter(|&&p| p >> lane & 1 == 1).count()
    }

    #[test]
    fn mixture_offers_each_pair_its_lanes_and_exchanges_every_plane() {
        // three species, two planes; lane j holds species j % 3 below and (j / 3) % 3 above
        let encode = |species: usize| [u64::from(species == 0), u64::from(species <= 1)];
        let mut window = [0u64; 4];
        for lane in 0..9 {
            let (down, up) = (encode(lane % 3), encode(lane / 3));
            for p in 0..2 {
                window[p] |= down[p] << lane;
                window[2 + p] |= up[p] << lane;
            }
        }
        let rule = Mixture::new(Sieve::ones(3).unwrap(), 0.25).unwrap();
        let bonds = rule.bonds(&[0.5], &[]).unwrap();
        let mut record = Record::default();
        let offers: Offers<u64> = rule.offer_pairs(&bonds[0][0], &window, &mut record);
        // pairs in order (0,1) (0,2) (1,0) (1,2) (2,0) (2,1): lane 3u + l
        let expected = [(0.75, 1 << 1), (0.75, 1 << 2), (0.25, 1 << 3)];
        assert_eq!(&record.0[..3], &expected);
        assert_eq!(record.0.len(), 6);
        let unequal = 0b111_111_111 & !(1 | 1 << 4 | 1 << 8);
        assert_eq!((offers.candidates, offers.swap), (unequal, unequal));
        rule.exchange(&mut window, offers.swap);
        for lane in 0..9u32 {
            let (down, up) = (
                species_of(&window[..2], lane),
                species_of(&window[2..], lane),
            );
            let (was_down, was_up) = (lane as usize % 3, lane as usize / 3);
            let moved = was_down != was_up;
            assert_eq!(
                (down, up),
                if moved {
                    (was_up, was_down)
                } else {
                    (was_down, was_up)
                }
            );
        }
    }

    #[test]
    fn mixture_refuses_bad_parameters() {
        let nine = Sieve::ones(MAX_SPECIES + 1).unwrap();
        assert!(Mixture::new(nine, 0.0).is_err());
        let mut sieve = [1.0; 9];
        sieve[3] = 7.0; // below the diagonal: ignored
        let rule = Mixture::new(Sieve::new(3, &sieve).unwrap(), 0.5).unwrap();
        let err = rule.bonds(&[0.6], &[]).unwrap_err().to_string();
        assert!(err.starts_with("remix:") && err.contains("> 1"), "{err}");
        assert!(Mixture::new(Sieve::ones(2).unwrap(), -0.1).is_err());
    }
}
