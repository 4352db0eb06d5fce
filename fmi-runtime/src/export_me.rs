//! `__export_model_exchange!`: the Model Exchange functions `export_fmu!(Model, model_exchange)`
//! adds to the common and co-simulation ones, each a one-line forward to [`crate::ffi_me`].

/// Internal to [`crate::export_fmu!`]: every FMI 2.0 Model Exchange function.
#[doc(hidden)]
#[macro_export]
macro_rules! __export_model_exchange {
    ($model:ty) => {
        /// FMI 2.0 `fmi2SetTime`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2SetTime(
            c: $crate::c_types::fmi2Component,
            time: $crate::c_types::fmi2Real,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe { $crate::ffi_me::set_time::<$model>(c, time) }
        }

        /// FMI 2.0 `fmi2SetContinuousStates`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2SetContinuousStates(
            c: $crate::c_types::fmi2Component,
            x: *const $crate::c_types::fmi2Real,
            nx: usize,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe { $crate::ffi_me::set_continuous_states::<$model>(c, x, nx) }
        }

        /// FMI 2.0 `fmi2GetDerivatives`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2GetDerivatives(
            c: $crate::c_types::fmi2Component,
            derivatives: *mut $crate::c_types::fmi2Real,
            nx: usize,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe { $crate::ffi_me::get_derivatives::<$model>(c, derivatives, nx) }
        }

        /// FMI 2.0 `fmi2GetEventIndicators`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2GetEventIndicators(
            c: $crate::c_types::fmi2Component,
            event_indicators: *mut $crate::c_types::fmi2Real,
            ni: usize,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe { $crate::ffi_me::get_event_indicators::<$model>(c, event_indicators, ni) }
        }

        /// FMI 2.0 `fmi2GetContinuousStates`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2GetContinuousStates(
            c: $crate::c_types::fmi2Component,
            x: *mut $crate::c_types::fmi2Real,
            nx: usize,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe { $crate::ffi_me::get_continuous_states::<$model>(c, x, nx) }
        }

        /// FMI 2.0 `fmi2GetNominalsOfContinuousStates`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(
            c: $crate::c_types::fmi2Component,
            x_nominal: *mut $crate::c_types::fmi2Real,
            nx: usize,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe { $crate::ffi_me::get_nominals_of_continuous_states::<$model>(c, x_nominal, nx) }
        }

        /// FMI 2.0 `fmi2EnterEventMode`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2EnterEventMode(
            c: $crate::c_types::fmi2Component,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe { $crate::ffi_me::enter_event_mode::<$model>(c) }
        }

        /// FMI 2.0 `fmi2NewDiscreteStates`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2NewDiscreteStates(
            c: $crate::c_types::fmi2Component,
            event_info: *mut $crate::c_types::fmi2EventInfo,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe { $crate::ffi_me::new_discrete_states::<$model>(c, event_info) }
        }

        /// FMI 2.0 `fmi2EnterContinuousTimeMode`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(
            c: $crate::c_types::fmi2Component,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe { $crate::ffi_me::enter_continuous_time_mode::<$model>(c) }
        }

        /// FMI 2.0 `fmi2CompletedIntegratorStep`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2CompletedIntegratorStep(
            c: $crate::c_types::fmi2Component,
            no_set_fmu_state_prior_to_current_point: $crate::c_types::fmi2Boolean,
            enter_event_mode: *mut $crate::c_types::fmi2Boolean,
            terminate_simulation: *mut $crate::c_types::fmi2Boolean,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe {
                $crate::ffi_me::completed_integrator_step::<$model>(
                    c,
                    no_set_fmu_state_prior_to_current_point,
                    enter_event_mode,
                    terminate_simulation,
                )
            }
        }
    };
}
