//! The deferred-destruction queue: each entry waits for one timeline value, the value of the
//! last submission that could use what it destroys, and is released once the device's
//! timeline has reached it.
//!
//! Why the key is the latest submitted value at the time of the drop: an object is retired
//! when its owner drops it, and every owner drops only after the submission that last records
//! it has been made (the renderer records and submits a frame in one call; the editor replaces
//! its viewport and preview images between frames or after their UI pass is submitted). So
//! no submission after the drop can reference it, and waiting for the latest one at drop time
//! is exactly enough: neither "device idle" nor any later frame. A per-object `last_use`
//! stamped at submit would give the same value for every object a frame uses, at the cost
//! of touching each one per frame.

/// Entries waiting for their timeline value, in the order they were retired.
pub(crate) struct RetireQueue<T> {
    entries: Vec<(u64, T)>,
}

impl<T> Default for RetireQueue<T> {
    fn default() -> Self {
        RetireQueue { entries: Vec::new() }
    }
}

impl<T> RetireQueue<T> {
    /// Queues `entry` until the timeline reaches `after`.
    pub fn push(&mut self, after: u64, entry: T) {
        self.entries.push((after, entry));
    }

    /// Removes and returns the entries whose value the timeline has reached (`completed`).
    pub fn take_ready(&mut self, completed: u64) -> Vec<T> {
        let (ready, waiting) = std::mem::take(&mut self.entries)
            .into_iter()
            .partition::<Vec<_>, _>(|(after, _)| *after <= completed);
        self.entries = waiting;
        ready.into_iter().map(|(_, entry)| entry).collect()
    }

    /// Removes and returns every entry (the device is idle and about to go).
    pub fn take_all(&mut self) -> Vec<T> {
        self.entries.drain(..).map(|(_, entry)| entry).collect()
    }

    /// Entries waiting.
    pub fn len(&self) -> usize {
        self.entries.len()
    }
}

#[cfg(test)]
mod tests {
    use super::RetireQueue;

    #[test]
    fn an_entry_waits_for_exactly_its_submission() {
        let mut queue = RetireQueue::default();
        queue.push(3, "image");
        assert!(queue.take_ready(2).is_empty());
        assert_eq!(queue.take_ready(3), ["image"]);
        assert_eq!(queue.len(), 0);
    }

    #[test]
    fn later_submissions_do_not_hold_back_earlier_entries() {
        let mut queue = RetireQueue::default();
        queue.push(1, "dropped after frame 1");
        queue.push(1, "also after frame 1");
        queue.push(4, "dropped after frame 4");
        assert_eq!(queue.take_ready(2), ["dropped after frame 1", "also after frame 1"]);
        assert_eq!(queue.len(), 1);
        assert_eq!(queue.take_all(), ["dropped after frame 4"]);
    }

    /// On the device: a submission held back by a timeline the test signals from the host.
    #[test]
    fn a_retirement_waits_for_the_submission_in_flight_at_drop_and_no_later_one() {
        use crate::context::{DeviceDesc, InstanceDesc, Validation};
        use ash::vk;
        use std::sync::atomic::{AtomicUsize, Ordering};
        use std::sync::Arc;
        let device = crate::create_device(
            &InstanceDesc { validation: Validation::from_env(), surface_extensions: Vec::new() },
            &DeviceDesc::from_env(),
        )
        .expect("device");
        let log = device.instance.messages();
        let mut gate_type = vk::SemaphoreTypeCreateInfo::default()
            .semaphore_type(vk::SemaphoreType::TIMELINE)
            .initial_value(0);
        // SAFETY: plain object creation; destroyed below once nothing waits on it.
        let gate = unsafe {
            device.raw.create_semaphore(&vk::SemaphoreCreateInfo::default().push_next(&mut gate_type), None)
        }
        .expect("gate semaphore");
        let open = |value: u64| {
            // SAFETY: the gate only moves forward.
            unsafe {
                device.raw.signal_semaphore(&vk::SemaphoreSignalInfo::default().semaphore(gate).value(value))
            }
            .expect("signal the gate")
        };
        let held = |value: u64| {
            [vk::SemaphoreSubmitInfo::default()
                .semaphore(gate)
                .value(value)
                .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)]
        };

        let in_flight = device.submit(&[], &held(1), &[], "held until the gate reaches 1").unwrap();
        let freed = Arc::new(AtomicUsize::new(0));
        let counter = freed.clone();
        device.retire(move |_| {
            counter.fetch_add(1, Ordering::SeqCst);
        });
        let later = device.submit(&[], &held(2), &[], "held until the gate reaches 2").unwrap();
        device.collect_garbage().unwrap();
        assert_eq!(freed.load(Ordering::SeqCst), 0, "the submission in flight at the drop may use it");

        open(1);
        device.wait_for(in_flight).unwrap();
        assert_eq!(freed.load(Ordering::SeqCst), 1, "freed once its submission finished");
        assert!(device.completed().unwrap() < later, "without waiting for the later submission");

        open(2);
        device.wait_for(later).unwrap();
        // SAFETY: every submission that waited on the gate has finished.
        unsafe { device.raw.destroy_semaphore(gate, None) };
        drop(device);
        let messages = log.messages();
        assert!(messages.is_empty(), "validation: {messages:?}");
    }

    #[test]
    fn nothing_submitted_yet_frees_at_once() {
        // Key 0: dropped before any submission, so the timeline's initial value releases it.
        let mut queue = RetireQueue::default();
        queue.push(0, "never used");
        assert_eq!(queue.take_ready(0), ["never used"]);
    }
}
