"""The paper's evaluation (§5): metrics, baselines, experiments and reports."""
