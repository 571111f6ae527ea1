// Daemon runtime: frame pool, bounded SPSC queues, stage threads, result store.
