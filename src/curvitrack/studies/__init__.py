"""The paper's experiments: metrics, tables, figures."""
