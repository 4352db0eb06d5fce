//! `export_fmu!`'s FMI 3.0 half: every function of the FMI 3.0 standard, exported.

/// Internal to [`crate::export_fmu!`]: every `fmi3*` function, each a one-line forward to its
/// generic body in [`crate::fmi3::ffi`] or [`crate::fmi3::ffi_me`].
#[doc(hidden)]
#[macro_export]
macro_rules! __export_fmi3 {
    ($model:ty) => {
        /// FMI 3.0 `fmi3GetVersion`.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub extern "C" fn fmi3GetVersion() -> *const ::std::ffi::c_char {
            $crate::fmi3::ffi::get_version()
        }

        $crate::__forward!(mod __fmi3_common, $model, fmi3::ffi, fmi3Status;
            fmi3SetDebugLogging = set_debug_logging(c: fmi3Instance, logging_on: fmi3Boolean,
                n_categories: usize, categories: *const fmi3String);
            fmi3InstantiateModelExchange = instantiate_model_exchange(instance_name: fmi3String,
                instantiation_token: fmi3String, resource_path: fmi3String,
                visible: fmi3Boolean, logging_on: fmi3Boolean,
                instance_environment: fmi3InstanceEnvironment,
                log_message: fmi3LogMessageCallback) -> fmi3Instance;
            fmi3InstantiateCoSimulation = instantiate_co_simulation(instance_name: fmi3String,
                instantiation_token: fmi3String, resource_path: fmi3String,
                visible: fmi3Boolean, logging_on: fmi3Boolean, event_mode_used: fmi3Boolean,
                early_return_allowed: fmi3Boolean,
                required_intermediate_variables: *const fmi3ValueReference,
                n_required_intermediate_variables: usize,
                instance_environment: fmi3InstanceEnvironment,
                log_message: fmi3LogMessageCallback,
                intermediate_update: fmi3IntermediateUpdateCallback) -> fmi3Instance;
            fmi3InstantiateScheduledExecution = instantiate_scheduled_execution(
                instance_name: fmi3String, instantiation_token: fmi3String,
                resource_path: fmi3String, visible: fmi3Boolean, logging_on: fmi3Boolean,
                instance_environment: fmi3InstanceEnvironment,
                log_message: fmi3LogMessageCallback, clock_update: fmi3ClockUpdateCallback,
                lock_preemption: fmi3LockPreemptionCallback,
                unlock_preemption: fmi3UnlockPreemptionCallback) -> fmi3Instance;
            fmi3FreeInstance = free_instance(c: fmi3Instance) -> ();
            fmi3EnterInitializationMode = enter_initialization_mode(c: fmi3Instance,
                tolerance_defined: fmi3Boolean, tolerance: fmi3Float64, start_time: fmi3Float64,
                stop_time_defined: fmi3Boolean, stop_time: fmi3Float64);
            fmi3ExitInitializationMode = exit_initialization_mode(c: fmi3Instance);
            fmi3Terminate = terminate(c: fmi3Instance);
            fmi3Reset = reset(c: fmi3Instance);
            fmi3GetFloat32 = get_float32(c: fmi3Instance, vr: *const fmi3ValueReference,
                nvr: usize, values: *mut fmi3Float32, n: usize);
            fmi3GetFloat64 = get_float64(c: fmi3Instance, vr: *const fmi3ValueReference,
                nvr: usize, values: *mut fmi3Float64, n: usize);
            fmi3GetInt8 = get_int8(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize,
                values: *mut fmi3Int8, n: usize);
            fmi3GetUInt8 = get_uint8(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize,
                values: *mut fmi3UInt8, n: usize);
            fmi3GetInt16 = get_int16(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize,
                values: *mut fmi3Int16, n: usize);
            fmi3GetUInt16 = get_uint16(c: fmi3Instance, vr: *const fmi3ValueReference,
                nvr: usize, values: *mut fmi3UInt16, n: usize);
            fmi3GetInt32 = get_int32(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize,
                values: *mut fmi3Int32, n: usize);
            fmi3GetUInt32 = get_uint32(c: fmi3Instance, vr: *const fmi3ValueReference,
                nvr: usize, values: *mut fmi3UInt32, n: usize);
            fmi3GetInt64 = get_int64(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize,
                values: *mut fmi3Int64, n: usize);
            fmi3GetUInt64 = get_uint64(c: fmi3Instance, vr: *const fmi3ValueReference,
                nvr: usize, values: *mut fmi3UInt64, n: usize);
            fmi3GetBoolean = get_boolean(c: fmi3Instance, vr: *const fmi3ValueReference,
                nvr: usize, values: *mut fmi3Boolean, n: usize);
            fmi3GetString = get_string(c: fmi3Instance, vr: *const fmi3ValueReference,
                nvr: usize, values: *mut fmi3String, n: usize);
            fmi3GetBinary = get_binary(c: fmi3Instance, vr: *const fmi3ValueReference,
                nvr: usize, sizes: *mut usize, values: *mut fmi3Binary, n: usize);
            fmi3GetClock = get_clock(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize,
                values: *mut fmi3Clock);
            fmi3SetFloat32 = set_float32(c: fmi3Instance, vr: *const fmi3ValueReference,
                nvr: usize, values: *const fmi3Float32, n: usize);
            fmi3SetFloat64 = set_float64(c: fmi3Instance, vr: *const fmi3ValueReference,
                nvr: usize, values: *const fmi3Float64, n: usize);
            fmi3SetInt8 = set_int8(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize,
                values: *const fmi3Int8, n: usize);
            fmi3SetUInt8 = set_uint8(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize,
                values: *const fmi3UInt8, n: usize);
            fmi3SetInt16 = set_int16(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize,
                values: *const fmi3Int16, n: usize);
            fmi3SetUInt16 = set_uint16(c: fmi3Instance, vr: *const fmi3ValueReference,
                nvr: usize, values: *const fmi3UInt16, n: usize);
            fmi3SetInt32 = set_int32(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize,
                values: *const fmi3Int32, n: usize);
            fmi3SetUInt32 = set_uint32(c: fmi3Instance, vr: *const fmi3ValueReference,
                nvr: usize, values: *const fmi3UInt32, n: usize);
            fmi3SetInt64 = set_int64(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize,
                values: *const fmi3Int64, n: usize);
            fmi3SetUInt64 = set_uint64(c: fmi3Instance, vr: *const fmi3ValueReference,
                nvr: usize, values: *const fmi3UInt64, n: usize);
            fmi3SetBoolean = set_boolean(c: fmi3Instance, vr: *const fmi3ValueReference,
                nvr: usize, values: *const fmi3Boolean, n: usize);
            fmi3SetString = set_string(c: fmi3Instance, vr: *const fmi3ValueReference,
                nvr: usize, values: *const fmi3String, n: usize);
            fmi3SetBinary = set_binary(c: fmi3Instance, vr: *const fmi3ValueReference,
                nvr: usize, sizes: *const usize, values: *const fmi3Binary, n: usize);
            fmi3SetClock = set_clock(c: fmi3Instance, vr: *const fmi3ValueReference, nvr: usize,
                values: *const fmi3Clock);
            fmi3GetNumberOfVariableDependencies = get_number_of_variable_dependencies(
                c: fmi3Instance, vr: fmi3ValueReference, n: *mut usize);
            fmi3GetVariableDependencies = get_variable_dependencies(c: fmi3Instance,
                dependent: fmi3ValueReference, element_indices_of_dependent: *mut usize,
                independents: *mut fmi3ValueReference,
                element_indices_of_independents: *mut usize, kinds: *mut fmi3DependencyKind,
                n: usize);
            fmi3GetFMUState = get_fmu_state(c: fmi3Instance, fmu_state: *mut fmi3FMUState);
            fmi3SetFMUState = set_fmu_state(c: fmi3Instance, fmu_state: fmi3FMUState);
            fmi3FreeFMUState = free_fmu_state(c: fmi3Instance, fmu_state: *mut fmi3FMUState);
            fmi3SerializedFMUStateSize = serialized_fmu_state_size(c: fmi3Instance,
                fmu_state: fmi3FMUState, size: *mut usize);
            fmi3SerializeFMUState = serialize_fmu_state(c: fmi3Instance, fmu_state: fmi3FMUState,
                serialized_state: *mut fmi3Byte, size: usize);
            fmi3DeserializeFMUState = de_serialize_fmu_state(c: fmi3Instance,
                serialized_state: *const fmi3Byte, size: usize, fmu_state: *mut fmi3FMUState);
            fmi3GetDirectionalDerivative = get_directional_derivative(c: fmi3Instance,
                unknowns: *const fmi3ValueReference, n_unknowns: usize,
                knowns: *const fmi3ValueReference, n_knowns: usize, seed: *const fmi3Float64,
                n_seed: usize, sensitivity: *mut fmi3Float64, n_sensitivity: usize);
            fmi3GetAdjointDerivative = get_adjoint_derivative(c: fmi3Instance,
                unknowns: *const fmi3ValueReference, n_unknowns: usize,
                knowns: *const fmi3ValueReference, n_knowns: usize, seed: *const fmi3Float64,
                n_seed: usize, sensitivity: *mut fmi3Float64, n_sensitivity: usize);
            fmi3EnterConfigurationMode = enter_configuration_mode(c: fmi3Instance);
            fmi3ExitConfigurationMode = exit_configuration_mode(c: fmi3Instance);
            fmi3GetIntervalDecimal = get_interval_decimal(c: fmi3Instance,
                vr: *const fmi3ValueReference, nvr: usize, intervals: *mut fmi3Float64,
                qualifiers: *mut fmi3IntervalQualifier);
            fmi3GetIntervalFraction = get_interval_fraction(c: fmi3Instance,
                vr: *const fmi3ValueReference, nvr: usize, counters: *mut fmi3UInt64,
                resolutions: *mut fmi3UInt64, qualifiers: *mut fmi3IntervalQualifier);
            fmi3GetShiftDecimal = get_shift_decimal(c: fmi3Instance,
                vr: *const fmi3ValueReference, nvr: usize, shifts: *mut fmi3Float64);
            fmi3GetShiftFraction = get_shift_fraction(c: fmi3Instance,
                vr: *const fmi3ValueReference, nvr: usize, counters: *mut fmi3UInt64,
                resolutions: *mut fmi3UInt64);
            fmi3SetIntervalDecimal = set_interval_decimal(c: fmi3Instance,
                vr: *const fmi3ValueReference, nvr: usize, intervals: *const fmi3Float64);
            fmi3SetIntervalFraction = set_interval_fraction(c: fmi3Instance,
                vr: *const fmi3ValueReference, nvr: usize, counters: *const fmi3UInt64,
                resolutions: *const fmi3UInt64);
            fmi3SetShiftDecimal = set_shift_decimal(c: fmi3Instance,
                vr: *const fmi3ValueReference, nvr: usize, shifts: *const fmi3Float64);
            fmi3SetShiftFraction = set_shift_fraction(c: fmi3Instance,
                vr: *const fmi3ValueReference, nvr: usize, counters: *const fmi3UInt64,
                resolutions: *const fmi3UInt64);
            fmi3EvaluateDiscreteStates = evaluate_discrete_states(c: fmi3Instance);
            fmi3EnterStepMode = enter_step_mode(c: fmi3Instance);
            fmi3GetOutputDerivatives = get_output_derivatives(c: fmi3Instance,
                vr: *const fmi3ValueReference, nvr: usize, orders: *const fmi3Int32,
                values: *mut fmi3Float64, n: usize);
            fmi3DoStep = do_step(c: fmi3Instance, current_communication_point: fmi3Float64,
                communication_step_size: fmi3Float64,
                no_set_fmu_state_prior_to_current_point: fmi3Boolean,
                event_handling_needed: *mut fmi3Boolean, terminate_simulation: *mut fmi3Boolean,
                early_return: *mut fmi3Boolean, last_successful_time: *mut fmi3Float64);
            fmi3ActivateModelPartition = activate_model_partition(c: fmi3Instance,
                clock: fmi3ValueReference, time: fmi3Float64);
        );
        $crate::__forward!(mod __fmi3_model_exchange, $model, fmi3::ffi_me, fmi3Status;
            fmi3EnterEventMode = enter_event_mode(c: fmi3Instance);
            fmi3UpdateDiscreteStates = update_discrete_states(c: fmi3Instance,
                discrete_states_need_update: *mut fmi3Boolean,
                terminate_simulation: *mut fmi3Boolean,
                nominals_of_continuous_states_changed: *mut fmi3Boolean,
                values_of_continuous_states_changed: *mut fmi3Boolean,
                next_event_time_defined: *mut fmi3Boolean, next_event_time: *mut fmi3Float64);
            fmi3EnterContinuousTimeMode = enter_continuous_time_mode(c: fmi3Instance);
            fmi3CompletedIntegratorStep = completed_integrator_step(c: fmi3Instance,
                no_set_fmu_state_prior_to_current_point: fmi3Boolean,
                enter_event_mode: *mut fmi3Boolean, terminate_simulation: *mut fmi3Boolean);
            fmi3SetTime = set_time(c: fmi3Instance, time: fmi3Float64);
            fmi3SetContinuousStates = set_continuous_states(c: fmi3Instance,
                x: *const fmi3Float64, nx: usize);
            fmi3GetContinuousStateDerivatives = get_derivatives(c: fmi3Instance,
                derivatives: *mut fmi3Float64, nx: usize);
            fmi3GetEventIndicators = get_event_indicators(c: fmi3Instance,
                event_indicators: *mut fmi3Float64, ni: usize);
            fmi3GetContinuousStates = get_continuous_states(c: fmi3Instance,
                x: *mut fmi3Float64, nx: usize);
            fmi3GetNominalsOfContinuousStates = get_nominals_of_continuous_states(
                c: fmi3Instance, nominals: *mut fmi3Float64, nx: usize);
            fmi3GetNumberOfEventIndicators = get_number_of_event_indicators(c: fmi3Instance,
                n: *mut usize);
            fmi3GetNumberOfContinuousStates = get_number_of_continuous_states(c: fmi3Instance,
                n: *mut usize);
        );
    };
}
