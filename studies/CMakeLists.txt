# Study framework (issue 3): study runner, convergence table and writers. Case and study files
# (*.toml) live beside this file.
