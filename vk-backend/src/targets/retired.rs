//! Swapchains a rebuild replaced, kept until nothing can still use them.
//!
//! Submissions are on the device's timeline, presentation is not: without
//! VK_EXT_swapchain_maintenance1 (lavapipe 22.3 lacks it) nothing says when the presentation
//! engine has finished a present, and with it the wait on that present's semaphore and its
//! use of the image. What does say so is getting the image back: once image `i` has been
//! acquired again and the submission that waited on that acquire has finished, the present
//! of `i` before it has been processed. The presentation engine processes a surface's presents
//! in order, so once the first present of the new swapchain is proven processed that way,
//! every present of every older swapchain is too (the argument and the rule are ANGLE's,
//! `doc/PresentSemaphores.md`).
//!
//! So a retired swapchain waits for two events: the new swapchain's first present (of image
//! `k`), then another present of `k`, which implies `k` was acquired again and the submission
//! waiting on that acquire has been made. From there the device's timeline decides, like any
//! deferred destruction ([`Device::retire`] keyed to the latest submission). A rebuild before
//! that proof restarts the wait on the newer swapchain's first present.

use crate::context::Device;
use ash::vk;

/// What a rebuild takes out of use: the old swapchain (passed to the new one as
/// `oldSwapchain`), the views of its images, and its per-image present semaphores.
pub(super) struct OldSwapchain {
    pub raw: vk::SwapchainKHR,
    pub views: Vec<vk::ImageView>,
    pub rendered: Vec<vk::Semaphore>,
}

impl OldSwapchain {
    /// Destroys everything. The caller has proven that no submission and no present uses it.
    pub fn destroy(self, device: &Device) {
        // SAFETY: the caller's contract; the images go with the swapchain.
        unsafe {
            for view in self.views {
                device.raw.destroy_image_view(view, None);
            }
            for semaphore in self.rendered {
                device.raw.destroy_semaphore(semaphore, None);
            }
            if let Some(loader) = &device.swapchain_fn {
                loader.destroy_swapchain(self.raw, None);
            }
        }
    }
}

/// How far the proof that the presentation engine is done with a retired swapchain has come.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Proof {
    /// The current swapchain has not presented yet.
    FirstPresent,
    /// The current swapchain's first present was of this image: the next present of it ends
    /// the wait.
    PresentedAgain(u32),
}

/// The retired swapchains whose presents may still be pending.
#[derive(Default)]
pub(super) struct RetiredSwapchains {
    pending: Vec<(OldSwapchain, Proof)>,
}

/// Retired swapchains that may wait for presentation feedback at once. A window resized on
/// every frame never presents the same image twice from one swapchain, so the proof never
/// comes; past this many, the device is waited for (see [`Swapchain`]'s rebuild), which is the
/// only bound on presentation left without VK_EXT_swapchain_maintenance1.
///
/// [`Swapchain`]: super::Swapchain
pub(super) const MAX_PENDING: usize = 4;

impl RetiredSwapchains {
    /// Takes `old` out of use: it is the swapchain a new one was just created from (or
    /// nothing replaces it, when the device is idle).
    pub fn retire(&mut self, old: OldSwapchain) {
        // The older ones' proof was tied to a swapchain that is now retired as well: they wait
        // for the new swapchain's first present instead, which comes after all of theirs.
        for (_, proof) in &mut self.pending {
            *proof = Proof::FirstPresent;
        }
        self.pending.push((old, Proof::FirstPresent));
    }

    /// Notes that image `index` of the current swapchain has been presented, after the
    /// submission that rendered it, and returns the swapchains now proven unused by
    /// presentation: the caller retires them on the device's timeline from that submission.
    #[must_use]
    pub fn presented(&mut self, index: u32) -> Vec<OldSwapchain> {
        let mut proven = Vec::new();
        for (old, proof) in std::mem::take(&mut self.pending) {
            match proof {
                Proof::PresentedAgain(first) if first == index => proven.push(old),
                Proof::FirstPresent => self.pending.push((old, Proof::PresentedAgain(index))),
                waiting => self.pending.push((old, waiting)),
            }
        }
        proven
    }

    /// Swapchains still waiting for presentation feedback.
    pub fn len(&self) -> usize {
        self.pending.len()
    }

    /// Destroys every one. The caller has waited for the device to be idle.
    pub fn destroy_all(&mut self, device: &Device) {
        for (old, _) in self.pending.drain(..) {
            old.destroy(device);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{OldSwapchain, Proof, RetiredSwapchains};
    use ash::vk::{self, Handle};

    /// A stand-in swapchain (never given to Vulkan: these tests only follow the proof).
    fn old(id: u64) -> OldSwapchain {
        OldSwapchain { raw: vk::SwapchainKHR::from_raw(id), views: Vec::new(), rendered: Vec::new() }
    }

    fn ids(swapchains: &[OldSwapchain]) -> Vec<u64> {
        swapchains.iter().map(|s| s.raw.as_raw()).collect()
    }

    fn proofs(retired: &RetiredSwapchains) -> Vec<Proof> {
        retired.pending.iter().map(|(_, p)| *p).collect()
    }

    #[test]
    fn a_retired_swapchain_waits_until_the_first_presented_image_comes_back() {
        let mut retired = RetiredSwapchains::default();
        retired.retire(old(1));
        // The new swapchain's first present (image 2), then other images: not yet.
        assert!(retired.presented(2).is_empty());
        assert!(retired.presented(0).is_empty());
        assert!(retired.presented(1).is_empty());
        assert_eq!(proofs(&retired), [Proof::PresentedAgain(2)]);
        // Image 2 presented again: it was acquired again, so its first present was processed.
        assert_eq!(ids(&retired.presented(2)), [1]);
        assert_eq!(retired.len(), 0);
    }

    #[test]
    fn the_first_present_alone_proves_nothing() {
        let mut retired = RetiredSwapchains::default();
        retired.retire(old(1));
        assert!(retired.presented(0).is_empty(), "the same present cannot be its own proof");
        assert_eq!(ids(&retired.presented(0)), [1]);
    }

    #[test]
    fn a_rebuild_before_the_proof_waits_for_the_newest_first_present() {
        let mut retired = RetiredSwapchains::default();
        retired.retire(old(1));
        assert!(retired.presented(0).is_empty());
        // Rebuilt again before image 0 came back: both wait for the third swapchain's presents.
        retired.retire(old(2));
        assert_eq!(proofs(&retired), [Proof::FirstPresent, Proof::FirstPresent]);
        assert!(retired.presented(1).is_empty());
        assert!(retired.presented(0).is_empty(), "image 0 of the third swapchain is not the one");
        assert_eq!(ids(&retired.presented(1)), [1, 2]);
    }
}
