/// Where a long run is, for a progress bar: `done` of `total` steps, in `stage` (a camera's name, say).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Progress<'a> {
    pub stage: &'a str,
    pub done: usize,
    pub total: usize,
}

impl<'a> Progress<'a> {
    pub fn new(stage: &'a str, done: usize, total: usize) -> Self {
        Self { stage, done, total }
    }
}
