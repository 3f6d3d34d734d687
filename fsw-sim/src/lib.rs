//! Host-side simulator of the VIP strut-failure study.
