"""The viewer: figures, animations and the HTML replay of recorded runs."""
