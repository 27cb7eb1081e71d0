//! The shadow atlas: one depth image holding every shadow view's faces (a directional or spot
//! light's one, a point light's six), each a power-of-two square region found by a quadtree
//! allocator. When the requests do not fit, every one is halved until they do.

/// The atlas's side in texels unless `shadow_atlas_size` says otherwise.
pub const DEFAULT_SHADOW_ATLAS: u32 = 4096;

/// The smallest face a view is given: below it a shadow is more blur than shape.
pub const MIN_SHADOW_FACE: u32 = 32;

/// A square region of the atlas, in texels.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Region {
    /// Left edge.
    pub x: u32,
    /// Top edge.
    pub y: u32,
    /// Width and height.
    pub size: u32,
}

impl Region {
    /// Whether the two share a texel.
    pub fn overlaps(&self, other: &Region) -> bool {
        self.x < other.x + other.size
            && other.x < self.x + self.size
            && self.y < other.y + other.size
            && other.y < self.y + self.size
    }
}

/// Free squares of a power-of-two atlas, by size: taking one splits the smallest free square
/// that holds it into quarters until one is the right size.
struct Quadtree {
    /// Free squares' corners, per level (level l holds squares of `size >> l`).
    free: Vec<Vec<(u32, u32)>>,
    size: u32,
}

impl Quadtree {
    fn new(size: u32) -> Quadtree {
        let levels = size.trailing_zeros() as usize + 1;
        let mut free = vec![Vec::new(); levels];
        free[0].push((0, 0));
        Quadtree { free, size }
    }

    /// A free square of `size` (a power of two, at most the atlas), if one is left.
    fn take(&mut self, size: u32) -> Option<Region> {
        let level = (self.size / size).trailing_zeros() as usize;
        let from = (0..=level).rev().find(|&l| !self.free[l].is_empty())?;
        let (x, y) = self.free[from].pop()?;
        for l in from + 1..=level {
            // Split: keep the top-left quarter, free the other three (pushed so the next take
            // at this level prefers the top-right, then bottom-left, then bottom-right).
            let half = self.size >> l;
            self.free[l].extend([(x + half, y + half), (x, y + half), (x + half, y)]);
        }
        Some(Region { x, y, size })
    }
}

/// Places each view's faces (`requests[v]`: the side of each face in texels, powers of two;
/// views in order of importance) into an atlas of `atlas` texels a side. Every request is
/// halved until all fit (never below [`MIN_SHADOW_FACE`]); if even then they do not, the views
/// that fit keep their regions in order of importance and the rest get `None`.
pub fn pack(atlas: u32, requests: &[Vec<u32>]) -> Vec<Option<Vec<Region>>> {
    let atlas = atlas.next_power_of_two().max(MIN_SHADOW_FACE);
    let clamp = |size: u32, shift: u32| (size >> shift).clamp(MIN_SHADOW_FACE, atlas).next_power_of_two();
    let largest = requests.iter().flatten().copied().max().unwrap_or(MIN_SHADOW_FACE);
    // Enough halvings to bring the largest request down to the smallest face.
    let shifts = u32::BITS - (largest.min(atlas) / MIN_SHADOW_FACE).max(1).leading_zeros();
    for shift in 0..=shifts {
        if let Some(placed) = try_pack(atlas, requests, |s| clamp(s, shift), false) {
            return placed;
        }
    }
    try_pack(atlas, requests, |_| MIN_SHADOW_FACE, true).unwrap_or_default()
}

/// Places every face at `size_of` its request, largest first (so squares pack without gaps);
/// `None` when one does not fit, unless `partial`: then views that do not fit are left out.
fn try_pack(
    atlas: u32,
    requests: &[Vec<u32>],
    size_of: impl Fn(u32) -> u32,
    partial: bool,
) -> Option<Vec<Option<Vec<Region>>>> {
    let mut faces: Vec<(usize, usize, u32)> = (requests.iter().enumerate())
        .flat_map(|(v, sizes)| sizes.iter().enumerate().map(move |(f, &s)| (v, f, s)))
        .map(|(v, f, s)| (v, f, size_of(s)))
        .collect();
    if partial {
        // Views in order of importance, each whole or not at all.
        faces.sort_by_key(|&(v, f, _)| (v, f));
    } else {
        faces.sort_by_key(|&(v, f, s)| (std::cmp::Reverse(s), v, f));
    }
    let mut tree = Quadtree::new(atlas);
    let mut placed: Vec<Option<Vec<Region>>> =
        requests.iter().map(|r| Some(Vec::with_capacity(r.len()))).collect();
    let mut regions: Vec<Vec<Option<Region>>> = requests.iter().map(|r| vec![None; r.len()]).collect();
    for (v, f, size) in faces {
        if placed[v].is_none() {
            continue;
        }
        match tree.take(size) {
            Some(region) => regions[v][f] = Some(region),
            None if partial => placed[v] = None,
            None => return None,
        }
    }
    for (v, slot) in placed.iter_mut().enumerate() {
        if let Some(list) = slot {
            *list = regions[v].iter().map(|r| r.expect("every face of a placed view")).collect();
        }
    }
    Some(placed)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn all_disjoint_and_inside(atlas: u32, placed: &[Option<Vec<Region>>]) {
        let regions: Vec<Region> = placed.iter().flatten().flatten().copied().collect();
        for (i, a) in regions.iter().enumerate() {
            assert!(a.x + a.size <= atlas && a.y + a.size <= atlas, "{a:?} outside");
            for b in &regions[i + 1..] {
                assert!(!a.overlaps(b), "{a:?} overlaps {b:?}");
            }
        }
    }

    #[test]
    fn requests_that_fit_keep_their_size() {
        let requests = vec![vec![2048], vec![1024; 6], vec![512], vec![1024]];
        let placed = pack(4096, &requests);
        all_disjoint_and_inside(4096, &placed);
        for (request, placed) in requests.iter().zip(&placed) {
            let sizes: Vec<u32> = placed.as_ref().unwrap().iter().map(|r| r.size).collect();
            assert_eq!(&sizes, request);
        }
    }

    #[test]
    fn too_many_requests_are_halved_until_they_fit() {
        // Sixteen spot lights and a sun asking for 2048 each: 17 x 4 Mi texels in a 16 Mi atlas.
        let requests = vec![vec![2048]; 17];
        let placed = pack(4096, &requests);
        all_disjoint_and_inside(4096, &placed);
        assert!(placed.iter().all(|p| p.as_ref().is_some_and(|r| r[0].size == 512)), "{placed:?}");
    }

    #[test]
    fn past_the_smallest_faces_the_least_important_views_go() {
        // (128 / 32)^2 = 16 faces of the smallest size; 3 point lights need 18.
        let placed = pack(128, &[vec![64; 6], vec![64; 6], vec![64; 6]]);
        all_disjoint_and_inside(128, &placed);
        assert!(placed[0].is_some() && placed[1].is_some() && placed[2].is_none(), "{placed:?}");
        assert!(placed[0].as_ref().unwrap().iter().all(|r| r.size == MIN_SHADOW_FACE));
    }

    #[test]
    fn odd_sizes_and_an_empty_list_are_handled() {
        assert!(pack(4096, &[]).is_empty());
        let placed = pack(1000, &[vec![700], vec![3], vec![u32::MAX]]);
        all_disjoint_and_inside(1024, &placed);
        assert!(placed.iter().all(|p| p.as_ref().is_some_and(|r| r[0].size.is_power_of_two())));
    }
}
