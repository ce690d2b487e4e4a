"""Monte Carlo campaigns: per-run sampling, batched execution, resumable storage, summary."""
