"""Where a study's units run: in this process (:func:`run_local`) or as Dask tasks
(:func:`run_dask`). Either gives the same files, bit for bit.

- local: each segment runs the replicas of a Γ in parallel, each batch its discharges,
  on ``threads`` threads; Ctrl-C stops it within a second.
- Dask (a ``distributed.Client``): one task per chain (its segments in order) and one
  per discharge batch, each on ``threads_per_task`` threads, so several Γ and replicas
  run side by side on the workers. The folder must be shared by the workers (the same
  machine, or a shared file system). A study with flows adds one task per flow sequence
  (its segments in order, each flow single-threaded), after the chains of its Γ, so that
  independent sequences run side by side.
"""

from __future__ import annotations

from pathlib import Path

from .manifest import read_records, segment_unit, unit_done
from .spec import StudySpec
from .storage import gamma_name
from .units import run_batch, run_chain, run_flow_segment, run_segment, run_sequence

__all__ = ["run_dask", "run_local"]


def run_local(folder: Path, spec: StudySpec, threads: int, bar) -> None:
    """Every unit not done, in this process: segment by segment, the chains that lack a
    segment in one parallel call (each rebuilt from its checkpoint of the segment
    before), then each Γ's discharge batches, then its flow sequences segment by segment
    (a flow runs on one thread: ``threads`` does not change it)."""
    for g in spec.gammas:
        for a, b in spec.segments():
            records = read_records(folder, spec.key)
            group = [
                r for r in range(spec.protocol.replicas) if not unit_done(folder, records, segment_unit(g, r, a, b))
            ]
            if group:
                run_segment(folder, spec, g, group, a, b, threads)
                bar.update(len(group))
        for a, b in spec.batches():
            bar.update(run_batch(folder, spec, g, a, b, threads))
        for j, i in spec.sequences():
            for a, b in spec.flows.segments():
                bar.update(run_flow_segment(folder, spec, g, j, i, a, b))


def run_dask(folder: Path, spec: StudySpec, client, threads_per_task: int, bar) -> None:
    from distributed import as_completed

    spec_dict = spec.to_dict()
    folder_s = str(folder.resolve())
    futures = {}
    for g in spec.gammas:
        chains = [
            client.submit(
                run_chain,
                folder_s,
                spec_dict,
                g,
                r,
                threads_per_task,
                pure=False,
                key=f"chain-{spec.key}-{gamma_name(g)}-{r}",
            )
            for r in range(spec.protocol.replicas)
        ]
        for f in chains:
            futures[f] = "chain"
        for a, b in spec.batches():
            f = client.submit(
                run_batch,
                folder_s,
                spec_dict,
                g,
                a,
                b,
                threads_per_task,
                *chains,
                pure=False,
                key=f"batch-{spec.key}-{gamma_name(g)}-{a}",
            )
            futures[f] = "batch"
        for j, i in spec.sequences():
            f = client.submit(
                run_sequence, folder_s, spec_dict, g, j, i, *chains, pure=False,
                key=f"flow-{spec.key}-{gamma_name(g)}-{j}-{i}",
            )  # fmt: skip
            futures[f] = "flow"
    for f in as_completed(list(futures)):
        bar.update(f.result())
