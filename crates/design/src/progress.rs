/// Where a design run is, for a progress bar.
#[derive(Debug, Clone, Copy)]
pub struct Progress<'a> {
    pub stage: &'a str,
    pub done: usize,
    pub total: usize,
    /// The best merit so far (optimisation), or NaN.
    pub best_merit: f64,
}
