"""fpmpc inside other simulators: each integration imports its simulator only when used."""
