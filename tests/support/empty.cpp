// Keeps the test-support library non-empty while it has no shared fakes of its own.
