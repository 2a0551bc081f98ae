# The jobs library, below the HTTP front end: one JobMode per mode (its spec
# decoder and estimate for POST /jobs, its pipeline), the stages of a job, and
# what they share (the job's context, spill files, the cores' parallelism).
utcell_module(utcell_jobs DIR server/jobs
              DEPS utcell_api utcell_hw utcell_storage Threads::Threads)
