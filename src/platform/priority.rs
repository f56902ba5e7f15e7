//! The scheduling of the threads that keep time (the control loop; the simulated Uno, which a
//! real board's CPU never lets fall behind): a real-time priority where the system grants one,
//! so that the Rerun viewer, a camera or a build on the same laptop cannot push them past their
//! deadlines.
//! Linux's `SCHED_FIFO` needs root or `CAP_SYS_NICE` (or an rtprio limit in
//! `/etc/security/limits.conf`); failing that, a raised nice value; failing that, the loop runs
//! at normal priority and the status bar says so.

/// What the loop thread got.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum LoopPriority {
    /// `SCHED_FIFO` at this priority (1 to 99).
    RealTime(i32),
    /// The normal scheduler, at this nice value (below 0 is favoured).
    Raised(i32),
    /// Neither was allowed: why.
    Normal(String),
}

impl LoopPriority {
    /// For the status bar.
    pub fn label(&self) -> String {
        match self {
            LoopPriority::RealTime(p) => format!("RT {p}"),
            LoopPriority::Raised(n) => format!("nice {n}"),
            LoopPriority::Normal(_) => "normal priority".into(),
        }
    }
}

/// The real-time priority asked for: above the default of most threaded IRQ handlers' peers in
/// user space (1 to 49), below the kernel's own (50).
const RT_PRIORITY: i32 = 20;
const NICE: i32 = -10;

/// Raises the calling thread's priority as far as the system allows.
pub fn raise_current_thread() -> LoopPriority {
    #[cfg(target_os = "linux")]
    {
        let param = libc::sched_param {
            sched_priority: RT_PRIORITY,
        };
        // SAFETY: pid 0 is the calling thread; param is a valid sched_param.
        if unsafe { libc::sched_setscheduler(0, libc::SCHED_FIFO, &param) } == 0 {
            return LoopPriority::RealTime(RT_PRIORITY);
        }
        let rt_error = std::io::Error::last_os_error();
        // SAFETY: gettid takes no arguments and names the calling thread.
        let tid = unsafe { libc::gettid() };
        // SAFETY: setpriority on this thread's id; the id is a valid id_t.
        if unsafe { libc::setpriority(libc::PRIO_PROCESS, tid as libc::id_t, NICE) } == 0 {
            return LoopPriority::Raised(NICE);
        }
        LoopPriority::Normal(format!(
            "no real-time priority ({rt_error}); run with CAP_SYS_NICE or an rtprio limit"
        ))
    }
    #[cfg(not(target_os = "linux"))]
    {
        LoopPriority::Normal("real-time priority is set on Linux only".into())
    }
}

#[cfg(all(test, target_os = "linux"))]
mod tests {
    use super::*;

    #[test]
    fn the_thread_gets_what_it_reports() {
        let (got, policy, nice) = std::thread::spawn(|| {
            let got = raise_current_thread();
            // SAFETY: queries of the calling thread's own scheduling.
            let policy = unsafe { libc::sched_getscheduler(0) };
            let nice =
                unsafe { libc::getpriority(libc::PRIO_PROCESS, libc::gettid() as libc::id_t) };
            (got, policy, nice)
        })
        .join()
        .unwrap();
        match got {
            LoopPriority::RealTime(p) => {
                assert_eq!(policy, libc::SCHED_FIFO);
                assert_eq!(p, RT_PRIORITY);
            }
            LoopPriority::Raised(n) => {
                assert_eq!(policy, libc::SCHED_OTHER);
                assert_eq!(nice, n);
            }
            LoopPriority::Normal(why) => {
                assert_eq!(policy, libc::SCHED_OTHER);
                assert!(why.contains("CAP_SYS_NICE"), "{why}");
            }
        }
        // Only that thread was raised.
        assert_eq!(unsafe { libc::sched_getscheduler(0) }, libc::SCHED_OTHER);
    }
}
