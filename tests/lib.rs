//! Shared helpers of the workspace's validation and regression tests.
