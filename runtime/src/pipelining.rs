//! Frame pipelining: the update and extraction of frame N+1 run on their own thread while the
//! main thread plans, records and submits frame N.

use crate::scenes::LoadedScene;
use coal_engine::frame::FrameScene;
use coal_engine::profile::Profiler;
use std::sync::mpsc;
use std::thread::JoinHandle;

/// A thread that owns the scene: asked for a frame, it updates the scene by `dt` and extracts
/// the frame, while the caller works on the previous one.
pub struct UpdateThread {
    requests: Option<mpsc::Sender<(f32, f32, Option<coal_lua::Input>)>>,
    frames: mpsc::Receiver<FrameScene>,
    handle: Option<JoinHandle<LoadedScene>>,
}

impl UpdateThread {
    /// Moves `scene` onto a new thread named "update".
    pub fn spawn(mut scene: LoadedScene, profiler: Profiler) -> UpdateThread {
        let (request_tx, request_rx) = mpsc::channel::<(f32, f32, Option<coal_lua::Input>)>();
        let (frame_tx, frame_rx) = mpsc::channel();
        let handle = std::thread::Builder::new()
            .name("update".into())
            .spawn(move || {
                profiler.name_thread("update");
                for (dt, aspect, input) in request_rx {
                    if let Some(input) = input {
                        scene.input = input;
                    }
                    if dt > 0.0 {
                        let _span = profiler.span("update");
                        scene.update(dt);
                    }
                    let frame = {
                        let _span = profiler.span("extract");
                        scene.frame(aspect)
                    };
                    if frame_tx.send(frame).is_err() {
                        break;
                    }
                }
                scene
            })
            .ok();
        UpdateThread { requests: Some(request_tx), frames: frame_rx, handle }
    }

    /// Starts the next frame: advance by `dt` seconds (0: no update), extract for `aspect`.
    pub fn request(&self, dt: f32, aspect: f32) {
        if let Some(tx) = &self.requests {
            let _ = tx.send((dt, aspect, None));
        }
    }

    /// [`UpdateThread::request`], with the input the scene's scripts see during this update.
    pub fn request_with_input(&self, dt: f32, aspect: f32, input: coal_lua::Input) {
        if let Some(tx) = &self.requests {
            let _ = tx.send((dt, aspect, Some(input)));
        }
    }

    /// The frame of the oldest request (blocks until it is ready); `None` if the thread died.
    pub fn receive(&self) -> Option<FrameScene> {
        self.frames.recv().ok()
    }

    /// Stops the thread and gives the scene back.
    pub fn join(mut self) -> Option<LoadedScene> {
        self.requests = None;
        self.handle.take().and_then(|h| h.join().ok())
    }
}
