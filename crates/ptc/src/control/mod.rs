//! Infinite-time controllers (ITCs) and the prescribed-time transform.
