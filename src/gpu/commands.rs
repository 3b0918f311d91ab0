//! Command recording, submission and GPU timing.
//!
//! Work is recorded into one command buffer, reset and reused for every
//! submission, and submitted with a timeline semaphore signal; waiting on that value is the only way the host
//! learns the GPU is done. Passes are timed with timestamp queries.

use ash::vk;

use super::context::Gpu;
use super::error::{GpuError, GpuResult, VkContext};
use super::sync::{barrier, memory_barrier, Access};

/// A command pool, its one reusable command buffer, and the timeline
/// semaphore that tracks its submissions.
pub struct Submitter {
    pool: vk::CommandPool,
    /// Allocated on first use, then reset and re-recorded for every
    /// submission (each is waited for before the next).
    cmd: Option<vk::CommandBuffer>,
    timeline: vk::Semaphore,
    value: u64,
}

impl Submitter {
    pub fn new(gpu: &Gpu) -> GpuResult<Submitter> {
        let info = vk::CommandPoolCreateInfo::default()
            .queue_family_index(gpu.queue_family)
            .flags(vk::CommandPoolCreateFlags::TRANSIENT);
        // SAFETY: valid device and create info.
        let pool =
            unsafe { gpu.device.create_command_pool(&info, None) }.vk("vkCreateCommandPool")?;
        let mut kind = vk::SemaphoreTypeCreateInfo::default()
            .semaphore_type(vk::SemaphoreType::TIMELINE)
            .initial_value(0);
        let info = vk::SemaphoreCreateInfo::default().push_next(&mut kind);
        // SAFETY: as above.
        let timeline =
            match unsafe { gpu.device.create_semaphore(&info, None) }.vk("vkCreateSemaphore") {
                Ok(t) => t,
                Err(e) => {
                    // SAFETY: the pool has no command buffers yet.
                    unsafe { gpu.device.destroy_command_pool(pool, None) };
                    return Err(e);
                }
            };
        Ok(Submitter {
            pool,
            cmd: None,
            timeline,
            value: 0,
        })
    }

    /// Records with `record`, submits, and waits for the timeline to reach
    /// this submission's value.
    pub fn run(
        &mut self,
        gpu: &Gpu,
        record: impl FnOnce(vk::CommandBuffer) -> GpuResult<()>,
    ) -> GpuResult<()> {
        let d = &gpu.device;
        let cmd = match self.cmd {
            Some(cmd) => {
                // SAFETY: the last submission was waited for (or never
                // reached the queue), so nothing from this pool is pending.
                unsafe { d.reset_command_pool(self.pool, vk::CommandPoolResetFlags::empty()) }
                    .vk("vkResetCommandPool")?;
                cmd
            }
            None => {
                let alloc = vk::CommandBufferAllocateInfo::default()
                    .command_pool(self.pool)
                    .level(vk::CommandBufferLevel::PRIMARY)
                    .command_buffer_count(1);
                // SAFETY: the pool belongs to this device and is used by one thread.
                let cmd = unsafe { d.allocate_command_buffers(&alloc) }
                    .vk("vkAllocateCommandBuffers")?[0];
                self.cmd = Some(cmd);
                cmd
            }
        };
        self.record_submit_wait(gpu, cmd, record)
    }

    fn record_submit_wait(
        &mut self,
        gpu: &Gpu,
        cmd: vk::CommandBuffer,
        record: impl FnOnce(vk::CommandBuffer) -> GpuResult<()>,
    ) -> GpuResult<()> {
        let d = &gpu.device;
        let begin = vk::CommandBufferBeginInfo::default()
            .flags(vk::CommandBufferUsageFlags::ONE_TIME_SUBMIT);
        // SAFETY: a command buffer in the initial state (new or reset).
        unsafe { d.begin_command_buffer(cmd, &begin) }.vk("vkBeginCommandBuffer")?;
        record(cmd)?;
        // SAFETY: recording state.
        unsafe { d.end_command_buffer(cmd) }.vk("vkEndCommandBuffer")?;
        let target = self.value + 1;
        let cmds = [vk::CommandBufferSubmitInfo::default().command_buffer(cmd)];
        let signals = [vk::SemaphoreSubmitInfo::default()
            .semaphore(self.timeline)
            .value(target)
            .stage_mask(vk::PipelineStageFlags2::ALL_COMMANDS)];
        let submit = vk::SubmitInfo2::default()
            .command_buffer_infos(&cmds)
            .signal_semaphore_infos(&signals);
        // SAFETY: the command buffer is executable; the queue is used from
        // one thread at a time (the `Gpu` is not shared across threads
        // without a lock).
        unsafe { d.queue_submit2(gpu.queue, &[submit], vk::Fence::null()) }.vk("vkQueueSubmit2")?;
        self.value = target;
        let semaphores = [self.timeline];
        let values = [target];
        let wait = vk::SemaphoreWaitInfo::default()
            .semaphores(&semaphores)
            .values(&values);
        // SAFETY: a timeline semaphore of this device.
        unsafe { d.wait_semaphores(&wait, u64::MAX) }.vk("vkWaitSemaphores")
    }

    /// Destroys the pool and semaphore; the GPU must be done with them.
    pub fn destroy(self, gpu: &Gpu) {
        // SAFETY: every submission was waited for in `run`.
        unsafe {
            gpu.device.destroy_semaphore(self.timeline, None);
            gpu.device.destroy_command_pool(self.pool, None);
        }
    }
}

/// Time spent in one named pass, in milliseconds.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct PassTime {
    pub pass: String,
    pub ms: f64,
}

/// Timestamp queries around named passes of one command buffer.
pub struct Timer {
    pool: vk::QueryPool,
    capacity: u32,
    labels: Vec<&'static str>,
    period_ns: f64,
    valid_mask: u64,
}

impl Timer {
    pub fn new(gpu: &Gpu, capacity: u32) -> GpuResult<Timer> {
        if gpu.info.timestamp_valid_bits == 0 {
            return Err(GpuError::MissingFeature {
                device: gpu.info.name.clone(),
                what: "timestamps on the graphics+compute queue".into(),
            });
        }
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(capacity);
        // SAFETY: valid device and create info.
        let pool = unsafe { gpu.device.create_query_pool(&info, None) }.vk("vkCreateQueryPool")?;
        let bits = gpu.info.timestamp_valid_bits;
        Ok(Timer {
            pool,
            capacity,
            labels: Vec::new(),
            period_ns: f64::from(gpu.info.timestamp_period_ns),
            valid_mask: if bits >= 64 {
                u64::MAX
            } else {
                (1u64 << bits) - 1
            },
        })
    }

    /// Makes room for `n` timestamps, replacing the pool if it is smaller
    /// (call between submissions, never while the pool is in use).
    pub fn ensure_capacity(&mut self, gpu: &Gpu, n: u32) -> GpuResult<()> {
        if n <= self.capacity {
            return Ok(());
        }
        let info = vk::QueryPoolCreateInfo::default()
            .query_type(vk::QueryType::TIMESTAMP)
            .query_count(n);
        // SAFETY: valid device and create info.
        let pool = unsafe { gpu.device.create_query_pool(&info, None) }.vk("vkCreateQueryPool")?;
        // SAFETY: every submission using the old pool has been waited for.
        unsafe { gpu.device.destroy_query_pool(self.pool, None) };
        self.pool = pool;
        self.capacity = n;
        Ok(())
    }

    /// Resets the pool; record before the first `mark`.
    pub fn reset(&mut self, gpu: &Gpu, cmd: vk::CommandBuffer) {
        self.labels.clear();
        // SAFETY: recording state; the pool is not in use by pending work.
        unsafe {
            gpu.device
                .cmd_reset_query_pool(cmd, self.pool, 0, self.capacity)
        };
    }

    /// Writes a timestamp after all prior work, behind an execution barrier
    /// (except the first); `label` names the pass that ends here (the first
    /// mark's label is ignored). Call outside render passes.
    pub fn mark(
        &mut self,
        gpu: &Gpu,
        cmd: vk::CommandBuffer,
        label: &'static str,
    ) -> GpuResult<()> {
        let index = self.labels.len() as u32;
        if index >= self.capacity {
            return Err(GpuError::Limit(format!(
                "more than {} timestamps",
                self.capacity
            )));
        }
        self.labels.push(label);
        if index > 0 {
            // Every earlier pass ends before this stamp and every later one
            // starts after it, so each pass's time is its own.
            let all = Access {
                stage: vk::PipelineStageFlags2::ALL_COMMANDS,
                access: vk::AccessFlags2::NONE,
                layout: vk::ImageLayout::UNDEFINED,
            };
            barrier(&gpu.device, cmd, &[memory_barrier(all, all)], &[]);
        }
        // SAFETY: recording state; `index` was reset in this command buffer.
        unsafe {
            gpu.device.cmd_write_timestamp2(
                cmd,
                vk::PipelineStageFlags2::ALL_COMMANDS,
                self.pool,
                index,
            )
        };
        Ok(())
    }

    /// Reads the pass times after the command buffer has completed.
    pub fn passes(&self, gpu: &Gpu) -> GpuResult<Vec<PassTime>> {
        let n = self.labels.len();
        if n < 2 {
            return Ok(Vec::new());
        }
        let mut stamps = vec![0u64; n];
        // SAFETY: the submission containing these queries has completed.
        unsafe {
            gpu.device.get_query_pool_results(
                self.pool,
                0,
                &mut stamps,
                vk::QueryResultFlags::TYPE_64 | vk::QueryResultFlags::WAIT,
            )
        }
        .vk("vkGetQueryPoolResults")?;
        Ok((1..n)
            .map(|i| {
                let ticks = stamps[i].wrapping_sub(stamps[i - 1]) & self.valid_mask;
                PassTime {
                    pass: self.labels[i].to_string(),
                    ms: ticks as f64 * self.period_ns / 1e6,
                }
            })
            .collect())
    }

    pub fn destroy(self, gpu: &Gpu) {
        // SAFETY: no pending work uses the pool.
        unsafe { gpu.device.destroy_query_pool(self.pool, None) };
    }
}
