"""The command line: argument parsing and terminal output of every command, nothing else."""
