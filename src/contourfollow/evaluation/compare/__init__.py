"""``contourfollow compare``: the runs (speed scaling, tasks), the table (aggregation over seeds) and the report."""
