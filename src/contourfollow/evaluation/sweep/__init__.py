"""Monte Carlo campaigns: scenarios x seeds x fault settings x parameter variants, run in parallel (local
processes or Dask), recorded run by run in SQLite, summarised in a table, plots and a Markdown report."""
