# The server's store: SQLite schema, migrations and every SQL statement of the project.
