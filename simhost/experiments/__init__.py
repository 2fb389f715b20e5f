"""The paper's experiments on our scenes: episodes as jobs, worker pools (local or Ray), resumable
results, the benchmark, the sweeps, the conformance against the authors' agents, summaries, reports
and figures."""
