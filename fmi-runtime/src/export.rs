//! [`export_fmu!`]: the only per-unit code.

/// Emits every FMI 2.0 common and co-simulation function as an exported `extern "C"` symbol,
/// each a one-line forward to the generic function of the same name in [`crate::ffi`].
///
/// Use once per cdylib (the symbols are unmangled):
///
/// ```ignore
/// fmi_runtime::export_fmu!(fmu_units::robot_arm3::RobotArm3);
/// ```
///
/// A unit that also implements [`crate::ModelExchange`] exports the Model Exchange functions
/// from the same binary as well:
///
/// ```ignore
/// fmi_runtime::export_fmu!(fmu_units::robot_arm3::RobotArm3, model_exchange);
/// ```
#[macro_export]
macro_rules! export_fmu {
    ($model:ty, model_exchange) => {
        $crate::export_fmu!($model);
        $crate::__export_model_exchange!($model);
    };
    ($model:ty) => {
        // Every function forwards its arguments unchanged; the caller (the master) upholds the
        // FMI 2.0 contract of the function, which is exactly what the forwarded-to function
        // requires (see `fmi_runtime::ffi`).

        /// FMI 2.0 `fmi2GetTypesPlatform`.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub extern "C" fn fmi2GetTypesPlatform() -> *const ::std::ffi::c_char {
            $crate::ffi::get_types_platform()
        }

        /// FMI 2.0 `fmi2GetVersion`.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub extern "C" fn fmi2GetVersion() -> *const ::std::ffi::c_char {
            $crate::ffi::get_version()
        }

        /// FMI 2.0 `fmi2SetDebugLogging`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2SetDebugLogging(
            c: $crate::c_types::fmi2Component,
            logging_on: $crate::c_types::fmi2Boolean,
            n_categories: usize,
            categories: *const $crate::c_types::fmi2String,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe {
                $crate::ffi::set_debug_logging::<$model>(c, logging_on, n_categories, categories)
            }
        }

        /// FMI 2.0 `fmi2Instantiate`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2Instantiate(
            instance_name: $crate::c_types::fmi2String,
            fmu_type: $crate::c_types::fmi2Type,
            fmu_guid: $crate::c_types::fmi2String,
            fmu_resource_location: $crate::c_types::fmi2String,
            functions: *const $crate::c_types::fmi2CallbackFunctions,
            visible: $crate::c_types::fmi2Boolean,
            logging_on: $crate::c_types::fmi2Boolean,
        ) -> $crate::c_types::fmi2Component {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe {
                $crate::ffi::instantiate::<$model>(
                    instance_name,
                    fmu_type,
                    fmu_guid,
                    fmu_resource_location,
                    functions,
                    visible,
                    logging_on,
                )
            }
        }

        /// FMI 2.0 `fmi2FreeInstance`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2FreeInstance(c: $crate::c_types::fmi2Component) {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe { $crate::ffi::free_instance::<$model>(c) }
        }

        /// FMI 2.0 `fmi2SetupExperiment`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2SetupExperiment(
            c: $crate::c_types::fmi2Component,
            tolerance_defined: $crate::c_types::fmi2Boolean,
            tolerance: $crate::c_types::fmi2Real,
            start_time: $crate::c_types::fmi2Real,
            stop_time_defined: $crate::c_types::fmi2Boolean,
            stop_time: $crate::c_types::fmi2Real,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe {
                $crate::ffi::setup_experiment::<$model>(
                    c,
                    tolerance_defined,
                    tolerance,
                    start_time,
                    stop_time_defined,
                    stop_time,
                )
            }
        }

        /// FMI 2.0 `fmi2EnterInitializationMode`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2EnterInitializationMode(
            c: $crate::c_types::fmi2Component,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe { $crate::ffi::enter_initialization_mode::<$model>(c) }
        }

        /// FMI 2.0 `fmi2ExitInitializationMode`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2ExitInitializationMode(
            c: $crate::c_types::fmi2Component,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe { $crate::ffi::exit_initialization_mode::<$model>(c) }
        }

        /// FMI 2.0 `fmi2Terminate`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2Terminate(
            c: $crate::c_types::fmi2Component,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe { $crate::ffi::terminate::<$model>(c) }
        }

        /// FMI 2.0 `fmi2Reset`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2Reset(
            c: $crate::c_types::fmi2Component,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe { $crate::ffi::reset::<$model>(c) }
        }

        $crate::__export_get_set!(
            $model,
            fmi2GetReal,
            get_real,
            *mut $crate::c_types::fmi2Real
        );
        $crate::__export_get_set!(
            $model,
            fmi2GetInteger,
            get_integer,
            *mut $crate::c_types::fmi2Integer
        );
        $crate::__export_get_set!(
            $model,
            fmi2GetBoolean,
            get_boolean,
            *mut $crate::c_types::fmi2Boolean
        );
        $crate::__export_get_set!(
            $model,
            fmi2GetString,
            get_string,
            *mut $crate::c_types::fmi2String
        );
        $crate::__export_get_set!(
            $model,
            fmi2SetReal,
            set_real,
            *const $crate::c_types::fmi2Real
        );
        $crate::__export_get_set!(
            $model,
            fmi2SetInteger,
            set_integer,
            *const $crate::c_types::fmi2Integer
        );
        $crate::__export_get_set!(
            $model,
            fmi2SetBoolean,
            set_boolean,
            *const $crate::c_types::fmi2Boolean
        );
        $crate::__export_get_set!(
            $model,
            fmi2SetString,
            set_string,
            *const $crate::c_types::fmi2String
        );

        /// FMI 2.0 `fmi2GetFMUstate`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2GetFMUstate(
            c: $crate::c_types::fmi2Component,
            fmu_state: *mut $crate::c_types::fmi2FMUstate,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe { $crate::ffi::get_fmu_state::<$model>(c, fmu_state) }
        }

        /// FMI 2.0 `fmi2SetFMUstate`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2SetFMUstate(
            c: $crate::c_types::fmi2Component,
            fmu_state: $crate::c_types::fmi2FMUstate,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe { $crate::ffi::set_fmu_state::<$model>(c, fmu_state) }
        }

        /// FMI 2.0 `fmi2FreeFMUstate`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2FreeFMUstate(
            c: $crate::c_types::fmi2Component,
            fmu_state: *mut $crate::c_types::fmi2FMUstate,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe { $crate::ffi::free_fmu_state::<$model>(c, fmu_state) }
        }

        /// FMI 2.0 `fmi2SerializedFMUstateSize`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
            c: $crate::c_types::fmi2Component,
            fmu_state: $crate::c_types::fmi2FMUstate,
            size: *mut usize,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe { $crate::ffi::serialized_fmu_state_size::<$model>(c, fmu_state, size) }
        }

        /// FMI 2.0 `fmi2SerializeFMUstate`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2SerializeFMUstate(
            c: $crate::c_types::fmi2Component,
            fmu_state: $crate::c_types::fmi2FMUstate,
            serialized_state: *mut $crate::c_types::fmi2Byte,
            size: usize,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe {
                $crate::ffi::serialize_fmu_state::<$model>(c, fmu_state, serialized_state, size)
            }
        }

        /// FMI 2.0 `fmi2DeSerializeFMUstate`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
            c: $crate::c_types::fmi2Component,
            serialized_state: *const $crate::c_types::fmi2Byte,
            size: usize,
            fmu_state: *mut $crate::c_types::fmi2FMUstate,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe {
                $crate::ffi::de_serialize_fmu_state::<$model>(c, serialized_state, size, fmu_state)
            }
        }

        /// FMI 2.0 `fmi2GetDirectionalDerivative`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
            c: $crate::c_types::fmi2Component,
            v_unknown_ref: *const $crate::c_types::fmi2ValueReference,
            n_unknown: usize,
            v_known_ref: *const $crate::c_types::fmi2ValueReference,
            n_known: usize,
            dv_known: *const $crate::c_types::fmi2Real,
            dv_unknown: *mut $crate::c_types::fmi2Real,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe {
                $crate::ffi::get_directional_derivative::<$model>(
                    c,
                    v_unknown_ref,
                    n_unknown,
                    v_known_ref,
                    n_known,
                    dv_known,
                    dv_unknown,
                )
            }
        }

        /// FMI 2.0 `fmi2SetRealInputDerivatives`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
            c: $crate::c_types::fmi2Component,
            vr: *const $crate::c_types::fmi2ValueReference,
            nvr: usize,
            order: *const $crate::c_types::fmi2Integer,
            value: *const $crate::c_types::fmi2Real,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe { $crate::ffi::set_real_input_derivatives::<$model>(c, vr, nvr, order, value) }
        }

        /// FMI 2.0 `fmi2GetRealOutputDerivatives`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
            c: $crate::c_types::fmi2Component,
            vr: *const $crate::c_types::fmi2ValueReference,
            nvr: usize,
            order: *const $crate::c_types::fmi2Integer,
            value: *mut $crate::c_types::fmi2Real,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe { $crate::ffi::get_real_output_derivatives::<$model>(c, vr, nvr, order, value) }
        }

        /// FMI 2.0 `fmi2DoStep`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2DoStep(
            c: $crate::c_types::fmi2Component,
            current_communication_point: $crate::c_types::fmi2Real,
            communication_step_size: $crate::c_types::fmi2Real,
            no_set_fmu_state_prior_to_current_point: $crate::c_types::fmi2Boolean,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe {
                $crate::ffi::do_step::<$model>(
                    c,
                    current_communication_point,
                    communication_step_size,
                    no_set_fmu_state_prior_to_current_point,
                )
            }
        }

        /// FMI 2.0 `fmi2CancelStep`.
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2CancelStep(
            c: $crate::c_types::fmi2Component,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe { $crate::ffi::cancel_step::<$model>(c) }
        }

        $crate::__export_status!(
            $model,
            fmi2GetStatus,
            get_status,
            $crate::c_types::fmi2Status
        );
        $crate::__export_status!(
            $model,
            fmi2GetRealStatus,
            get_real_status,
            $crate::c_types::fmi2Real
        );
        $crate::__export_status!(
            $model,
            fmi2GetIntegerStatus,
            get_integer_status,
            $crate::c_types::fmi2Integer
        );
        $crate::__export_status!(
            $model,
            fmi2GetBooleanStatus,
            get_boolean_status,
            $crate::c_types::fmi2Boolean
        );
        $crate::__export_status!(
            $model,
            fmi2GetStringStatus,
            get_string_status,
            $crate::c_types::fmi2String
        );
    };
}

/// Internal to [`export_fmu!`]: one get/set function.
#[doc(hidden)]
#[macro_export]
macro_rules! __export_get_set {
    ($model:ty, $c_name:ident, $generic:ident, $value:ty) => {
        #[doc = concat!("FMI 2.0 `", stringify!($c_name), "`.")]
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn $c_name(
            c: $crate::c_types::fmi2Component,
            vr: *const $crate::c_types::fmi2ValueReference,
            nvr: usize,
            value: $value,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe { $crate::ffi::$generic::<$model>(c, vr, nvr, value) }
        }
    };
}

/// Internal to [`export_fmu!`]: one status query.
#[doc(hidden)]
#[macro_export]
macro_rules! __export_status {
    ($model:ty, $c_name:ident, $generic:ident, $value:ty) => {
        #[doc = concat!("FMI 2.0 `", stringify!($c_name), "`.")]
        ///
        /// # Safety
        /// The FMI 2.0 contract of the function.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn $c_name(
            c: $crate::c_types::fmi2Component,
            s: $crate::c_types::fmi2StatusKind,
            value: *mut $value,
        ) -> $crate::c_types::fmi2Status {
            // SAFETY: forwarded unchanged under the same FMI contract.
            unsafe { $crate::ffi::$generic::<$model>(c, s, value) }
        }
    };
}
