//! Fly-throughs: frames, reports, faults and interruptions, video, the walk kept clear of trunks,
//! shards of a walk on a Slurm farm.
//! One test binary, so that CI links wgpu once for all of them.

mod clear_walk;
mod farm;
mod fly;
mod fly_faults;
mod fly_video;
