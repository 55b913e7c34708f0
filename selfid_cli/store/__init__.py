"""The session folder: the manifest, the dataset's append-only journal, artifacts, durable writes."""
